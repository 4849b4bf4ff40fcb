//! The node hierarchy of a glTF scene: every node of the default scene (else the first; else
//! the nodes that are no node's child) with its world transform, parent × `matrix` (or
//! translation × rotation × scale), depth first in the file's order.

use glam::DMat4;

/// A node and where the hierarchy puts it.
pub struct Placed<'a> {
    /// The node.
    pub node: gltf::Node<'a>,
    /// World from node.
    pub world: DMat4,
}

/// The nodes of the scene to render, with their world transforms; appends a warning for
/// each scene that is not rendered.
///
/// # Errors
/// A node that is its own ancestor.
pub fn placed<'a>(
    doc: &'a gltf::Document,
    warnings: &mut Vec<String>,
) -> Result<Vec<Placed<'a>>, String> {
    let scene = doc.default_scene().or_else(|| doc.scenes().next());
    let roots: Vec<gltf::Node<'a>> = match &scene {
        Some(s) => s.nodes().collect(),
        None => {
            let mut child = vec![false; doc.nodes().len()];
            for n in doc.nodes() {
                for c in n.children() {
                    child[c.index()] = true;
                }
            }
            if doc.nodes().len() > 0 {
                warnings.push("no scene: the nodes that are no node's child are rendered".into());
            }
            doc.nodes().filter(|n| !child[n.index()]).collect()
        }
    };
    if let Some(s) = &scene {
        for other in doc.scenes().filter(|o| o.index() != s.index()) {
            warnings.push(format!(
                "scenes[{}] skipped (scenes[{}] is rendered)",
                other.index(),
                s.index()
            ));
        }
    }
    let mut out = Vec::new();
    // Depth first: (node, parent's world transform, its ancestors).
    let mut stack: Vec<(gltf::Node<'a>, DMat4, Vec<usize>)> = roots
        .into_iter()
        .rev()
        .map(|n| (n, DMat4::IDENTITY, Vec::new()))
        .collect();
    while let Some((node, parent, ancestors)) = stack.pop() {
        if ancestors.contains(&node.index()) {
            return Err(format!(
                "nodes[{}]: is its own ancestor (the hierarchy has a cycle)",
                node.index()
            ));
        }
        let local = DMat4::from_cols_array_2d(&node.transform().matrix().map(|c| c.map(f64::from)));
        let world = parent * local;
        let mut up = ancestors.clone();
        up.push(node.index());
        for c in node.children().collect::<Vec<_>>().into_iter().rev() {
            stack.push((c, world, up.clone()));
        }
        out.push(Placed { node, world });
    }
    Ok(out)
}
