//! `<default>` classes: nested, `class` and `childclass`, applied to an element.

use std::collections::HashMap;

use super::xml::El;

/// Attributes by element tag, as one default class sets them.
type TagDefaults = HashMap<String, Vec<(String, String)>>;

/// Default classes: per class, its parent and per element tag its attributes.
pub(super) struct Defaults {
    pub(super) classes: HashMap<String, (Option<String>, TagDefaults)>,
}

impl Defaults {
    pub(super) fn read(root: &El) -> Defaults {
        let mut d = Defaults {
            classes: HashMap::new(),
        };
        for el in root.children.iter().filter(|c| c.tag == "default") {
            d.add(el, None);
        }
        d
    }
    pub(super) fn add(&mut self, el: &El, parent: Option<&str>) {
        let name = el.get("class").unwrap_or("main").to_string();
        let mut tags: TagDefaults = HashMap::new();
        for c in el.children.iter().filter(|c| c.tag != "default") {
            tags.entry(c.tag.clone())
                .or_default()
                .extend(c.attrs.clone());
        }
        self.classes
            .insert(name.clone(), (parent.map(str::to_string), tags));
        for c in el.children.iter().filter(|c| c.tag == "default") {
            self.add(c, Some(&name));
        }
    }
    /// `el` with the attributes its class gives (its own win).
    pub(super) fn apply(&self, el: &El, class: &str) -> El {
        let mut chain = Vec::new();
        let mut c = Some(class.to_string());
        while let Some(name) = c {
            if chain.contains(&name) || chain.len() > 64 {
                break;
            }
            let parent = self.classes.get(&name).and_then(|(p, _)| p.clone());
            chain.push(name);
            c = parent;
        }
        let mut out = el.clone();
        for name in &chain {
            if let Some((_, tags)) = self.classes.get(name) {
                for (k, v) in tags.get(&el.tag).into_iter().flatten() {
                    if !out.attrs.iter().any(|(a, _)| a == k) {
                        out.attrs.push((k.clone(), v.clone()));
                    }
                }
            }
        }
        out
    }
}
