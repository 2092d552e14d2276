//! The files a URDF names (meshes, and an OBJ's material library), found
//! as ROS tools find them without a ROS installation.

/// Opens a mesh a URDF names: `package://PKG/rest` is looked for beside the
/// URDF and in the folders above it (as `PKG/rest`, then `rest`), `file://`
/// and absolute paths as they are, others relative to the URDF.
pub fn read_urdf_file(urdf: &str, name: &str) -> Result<Vec<u8>, String> {
    let dir = std::path::Path::new(urdf)
        .parent()
        .map(std::path::Path::to_path_buf)
        .unwrap_or_default();
    let mut candidates = Vec::new();
    if let Some(rest) = name.strip_prefix("package://") {
        let after_package = rest.split_once('/').map_or(rest, |(_, r)| r);
        let mut d = Some(dir.as_path());
        for _ in 0..4 {
            let Some(here) = d else { break };
            candidates.push(here.join(rest));
            candidates.push(here.join(after_package));
            d = here.parent();
        }
    } else if let Some(path) = name.strip_prefix("file://") {
        candidates.push(std::path::PathBuf::from(path));
    } else {
        candidates.push(dir.join(name));
    }
    for c in &candidates {
        if let Ok(bytes) = std::fs::read(c) {
            return Ok(bytes);
        }
    }
    Err(format!(
        "not found (looked at {})",
        candidates
            .iter()
            .map(|c| c.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    ))
}
