//! A read-only element tree of an XML document, built from quick-xml's
//! pull reader. COLLADA files are mostly long number lists in text:
//! roxmltree checks every character of them and took 36 ms over panda's
//! ten files, where this reader finds the next `<` with memchr and takes
//! 3 ms. It keeps only what the COLLADA reader asks: elements by local
//! name, their attributes and the text before their first child element.

use std::borrow::Cow;

use quick_xml::events::{BytesStart, Event};
use quick_xml::{Reader, XmlVersion};

/// Elements nested deeper than this are refused (no real file comes near).
const MAX_DEPTH: usize = 256;

/// The elements of one document, in document order (index 0 the root).
pub struct Tree<'i> {
    elements: Vec<Element<'i>>,
}

struct Element<'i> {
    /// The local name (any namespace prefix dropped).
    name: Box<str>,
    attributes: Vec<(Box<str>, Box<str>)>,
    /// Text and CDATA before the first child element.
    text: Option<Cow<'i, str>>,
    /// The element after the last of this one's descendants.
    end: u32,
    next_sibling: Option<u32>,
    has_children: bool,
}

/// One element of a `Tree`.
#[derive(Clone, Copy)]
pub struct Node<'a, 'i> {
    tree: &'a Tree<'i>,
    id: u32,
}

impl<'i> Tree<'i> {
    /// Reads `text` into a tree; the error names what is wrong and where
    /// (line and column).
    pub fn parse(text: &'i str) -> Result<Tree<'i>, String> {
        let mut reader = Reader::from_str(text);
        let at = |pos: u64| {
            let before = &text.as_bytes()[..(pos as usize).min(text.len())];
            let line = before.iter().filter(|&&b| b == b'\n').count() + 1;
            let column = before.iter().rev().take_while(|&&b| b != b'\n').count() + 1;
            format!("{line}:{column}")
        };
        let mut elements: Vec<Element<'i>> = Vec::new();
        // Open elements, and the last child seen of each.
        let mut open: Vec<(u32, Option<u32>)> = Vec::new();
        let mut closed_root = false;
        loop {
            let event = reader
                .read_event()
                .map_err(|e| format!("{e} at {}", at(reader.error_position())))?;
            match event {
                Event::Start(e) | Event::Empty(e) if closed_root => {
                    return Err(format!(
                        "a second root element <{}> at {}",
                        e.local_name().as_ref(),
                        at(reader.buffer_position())
                    ));
                }
                Event::Start(e) => {
                    let id = push(&mut elements, &mut open, &e)
                        .map_err(|m| format!("{m} at {}", at(reader.buffer_position())))?;
                    if open.len() >= MAX_DEPTH {
                        return Err(format!(
                            "elements nested over {MAX_DEPTH} deep at {}",
                            at(reader.buffer_position())
                        ));
                    }
                    open.push((id, None));
                }
                Event::Empty(e) => {
                    let id = push(&mut elements, &mut open, &e)
                        .map_err(|m| format!("{m} at {}", at(reader.buffer_position())))?;
                    elements[id as usize].end = id + 1;
                    closed_root |= open.is_empty();
                }
                Event::End(_) => {
                    // quick-xml has checked that the names match.
                    if let Some((id, _)) = open.pop() {
                        elements[id as usize].end = elements.len() as u32;
                    }
                    closed_root |= open.is_empty();
                }
                Event::Text(t) => add_text(&mut elements, &open, t.xml10_content()),
                Event::CData(c) => add_text(&mut elements, &open, c.xml10_content()),
                Event::GeneralRef(r) => {
                    let resolved = match r.resolve_char_ref() {
                        Ok(Some(c)) => c.to_string(),
                        Ok(None) => {
                            let name = r.xml10_content();
                            match quick_xml::escape::resolve_predefined_entity(&name) {
                                Some(s) => s.to_string(),
                                None => {
                                    return Err(format!(
                                        "unknown entity &{name}; at {}",
                                        at(reader.buffer_position())
                                    ))
                                }
                            }
                        }
                        Err(e) => return Err(format!("{e} at {}", at(reader.buffer_position()))),
                    };
                    add_text(&mut elements, &open, Cow::Owned(resolved));
                }
                Event::Eof => break,
                Event::Comment(_) | Event::Decl(_) | Event::PI(_) | Event::DocType(_) => {}
            }
        }
        if let Some(&(id, _)) = open.last() {
            return Err(format!(
                "<{}> is not closed at the end of the file",
                elements[id as usize].name
            ));
        }
        if elements.is_empty() {
            return Err("no root element".into());
        }
        Ok(Tree { elements })
    }

    /// The document's root element.
    pub fn root(&self) -> Node<'_, 'i> {
        Node { tree: self, id: 0 }
    }
}

/// Appends the element `e` as a child of the innermost open one.
fn push<'i>(
    elements: &mut Vec<Element<'i>>,
    open: &mut [(u32, Option<u32>)],
    e: &BytesStart,
) -> Result<u32, String> {
    let id = elements.len() as u32;
    let name = e.local_name().as_ref().into();
    let mut attributes = Vec::new();
    for a in e.attributes() {
        let a = a.map_err(|e| e.to_string())?;
        let value = a
            .normalized_value(XmlVersion::Implicit1_0)
            .map_err(|e| e.to_string())?;
        attributes.push((a.key.as_ref().into(), value.as_ref().into()));
    }
    if let Some((parent, last)) = open.last_mut() {
        if let Some(previous) = last.replace(id) {
            elements[previous as usize].next_sibling = Some(id);
        }
        elements[*parent as usize].has_children = true;
    }
    elements.push(Element {
        name,
        attributes,
        text: None,
        end: id + 1,
        next_sibling: None,
        has_children: false,
    });
    Ok(id)
}

/// Text inside the innermost open element, kept while it has no child yet.
fn add_text<'i>(elements: &mut [Element<'i>], open: &[(u32, Option<u32>)], piece: Cow<'i, str>) {
    let Some(&(id, None)) = open.last() else {
        return;
    };
    let text = &mut elements[id as usize].text;
    match text {
        None => *text = Some(piece),
        Some(t) => t.to_mut().push_str(&piece),
    }
}

impl<'a, 'i> Node<'a, 'i> {
    fn element(&self) -> &'a Element<'i> {
        &self.tree.elements[self.id as usize]
    }

    /// The local name, as roxmltree's `tag_name().name()`.
    pub fn name(&self) -> &'a str {
        &self.element().name
    }

    /// Whether the local name is `name`.
    pub fn has_tag_name(&self, name: &str) -> bool {
        *self.element().name == *name
    }

    /// The value of the attribute written `name` (its entities resolved).
    pub fn attribute(&self, name: &str) -> Option<&'a str> {
        self.element()
            .attributes
            .iter()
            .find(|(k, _)| **k == *name)
            .map(|(_, v)| &**v)
    }

    /// The text before the first child element, if there is any.
    pub fn text(&self) -> Option<&'a str> {
        self.element().text.as_deref()
    }

    /// The child elements in order.
    pub fn children(&self) -> impl Iterator<Item = Node<'a, 'i>> + 'a {
        let tree = self.tree;
        let first = self.element().has_children.then_some(self.id + 1);
        std::iter::successors(first, move |&id| tree.elements[id as usize].next_sibling)
            .map(move |id| Node { tree, id })
    }

    /// This element and every element inside it, in document order.
    pub fn descendants(&self) -> impl Iterator<Item = Node<'a, 'i>> + 'a {
        let tree = self.tree;
        (self.id..self.element().end).map(move |id| Node { tree, id })
    }
}
