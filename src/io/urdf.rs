//! Robot descriptions (URDF) from files: the file read within a size bound,
//! parsed by `urdf-rs`, its serial chain built by [`crate::robot::urdf`],
//! and the meshes it names found on disk (`package://`, `file://` and
//! paths relative to the URDF).

use std::path::{Path, PathBuf};

use crate::robot::urdf::{Chain, ChainError, ChainSpec};

/// The largest URDF read, bytes: the PR2's full description is 129 kB; a
/// file far past this is no robot description.
pub const MAX_URDF_BYTES: u64 = 16 * 1024 * 1024;

/// A robot description that could not be used: the file and the problem.
#[derive(Debug, thiserror::Error)]
#[error("{}: {problem}", path.display())]
pub struct RobotFileError {
    pub path: PathBuf,
    pub problem: RobotFileProblem,
}

/// What was wrong with a robot description.
#[derive(Debug, thiserror::Error)]
pub enum RobotFileProblem {
    #[error("cannot read: {0}")]
    Read(std::io::Error),
    #[error("{bytes} bytes, more than the {limit} a robot description may have")]
    TooLarge { bytes: u64, limit: u64 },
    #[error("not text (UTF-8)")]
    NotText,
    #[error("not a URDF description: {0}")]
    Malformed(String),
    #[error(transparent)]
    Chain(#[from] ChainError),
}

/// The description's text parsed (no file involved: the fuzzed reader).
pub fn parse_description(text: &str) -> Result<urdf_rs::Robot, RobotFileProblem> {
    if !text.contains("<robot") {
        return Err(RobotFileProblem::Malformed(
            "it has no <robot> element".to_owned(),
        ));
    }
    let tolerant = as_urdfdom_reads(text)?;
    urdf_rs::read_from_string(&tolerant)
        .map_err(|e| RobotFileProblem::Malformed(first_line(&e.to_string())))
}

/// The shapes a `<geometry>` may hold.
const SHAPES: [&str; 5] = ["box", "cylinder", "sphere", "mesh", "capsule"];

/// The description as urdfdom (ROS's reader) takes it: each `<geometry>`
/// keeps its first shape and nothing else (urdf-rs refuses any other child).
fn as_urdfdom_reads(text: &str) -> Result<String, RobotFileProblem> {
    let mut root: xml::Element = text
        .parse()
        .map_err(|e: xml::BuilderError| RobotFileProblem::Malformed(first_line(&e.to_string())))?;
    fn visit(element: &mut xml::Element) {
        if element.name == "geometry" {
            let mut shape = None;
            for child in std::mem::take(&mut element.children) {
                if let xml::Xml::ElementNode(e) = child
                    && shape.is_none()
                    && SHAPES.contains(&e.name.as_str())
                {
                    shape = Some(xml::Xml::ElementNode(e));
                }
            }
            element.children.extend(shape);
            return;
        }
        for child in &mut element.children {
            if let xml::Xml::ElementNode(e) = child {
                visit(e);
            }
        }
    }
    visit(&mut root);
    Ok(format!("{root}"))
}

/// The description's bytes parsed.
pub fn parse_description_bytes(bytes: &[u8]) -> Result<urdf_rs::Robot, RobotFileProblem> {
    let text = std::str::from_utf8(bytes).map_err(|_| RobotFileProblem::NotText)?;
    parse_description(text)
}

/// The first line of a parser's message, trimmed.
fn first_line(message: &str) -> String {
    message.lines().next().unwrap_or_default().trim().to_owned()
}

/// The description in `path`, parsed.
pub fn read_description(path: &Path) -> Result<urdf_rs::Robot, RobotFileError> {
    let fail = |problem| RobotFileError {
        path: path.to_owned(),
        problem,
    };
    let bytes = std::fs::metadata(path)
        .map_err(|e| fail(RobotFileProblem::Read(e)))?
        .len();
    if bytes > MAX_URDF_BYTES {
        return Err(fail(RobotFileProblem::TooLarge {
            bytes,
            limit: MAX_URDF_BYTES,
        }));
    }
    let data = std::fs::read(path).map_err(|e| fail(RobotFileProblem::Read(e)))?;
    parse_description_bytes(&data).map_err(fail)
}

/// The chain `spec` names in the description in `path`.
pub fn load_chain(path: &Path, spec: &ChainSpec) -> Result<Chain, RobotFileError> {
    let robot = read_description(path)?;
    let mut chain = Chain::from_description(&robot, spec).map_err(|e| RobotFileError {
        path: path.to_owned(),
        problem: RobotFileProblem::Chain(e),
    })?;
    chain.description_path = Some(path.to_owned());
    Ok(chain)
}

/// A mesh the description names that is not on disk.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("link {link}: mesh {filename} {reason}")]
pub struct MissingMesh {
    pub link: String,
    pub filename: String,
    pub reason: String,
}

/// Where a mesh file name of the description at `urdf_path` is on disk:
/// `package://NAME/rest` under a folder `NAME` beside the URDF or in one of
/// its parents, or under a `ROS_PACKAGE_PATH` entry; `file://` absolute; any
/// other name relative to the URDF's folder.
pub fn resolve_mesh(urdf_path: &Path, filename: &str) -> Result<PathBuf, String> {
    let urdf_dir = urdf_path.parent().unwrap_or(Path::new("."));
    if let Some(rest) = filename.strip_prefix("package://") {
        let (package, inside) = rest.split_once('/').unwrap_or((rest, ""));
        let mut roots: Vec<PathBuf> = urdf_dir.ancestors().map(Path::to_owned).collect();
        if let Some(paths) = std::env::var_os("ROS_PACKAGE_PATH") {
            roots.extend(std::env::split_paths(&paths));
        }
        for root in &roots {
            let candidate = root.join(package).join(inside);
            if candidate.is_file() {
                return Ok(candidate);
            }
            // A ROS_PACKAGE_PATH entry may be the package itself.
            if root.file_name().is_some_and(|n| n == package) && root.join(inside).is_file() {
                return Ok(root.join(inside));
            }
        }
        return Err(format!(
            "resolves nowhere (no package {package} beside {} or its parents, nor on ROS_PACKAGE_PATH)",
            urdf_path.display()
        ));
    }
    if filename.starts_with("http://") || filename.starts_with("https://") {
        return Err("is on the web; warpbench reads meshes from disk".to_owned());
    }
    let path = match filename.strip_prefix("file://") {
        Some(absolute) => PathBuf::from(absolute),
        None => urdf_dir.join(filename),
    };
    if path.is_file() {
        Ok(path)
    } else {
        Err(format!("is not a file ({})", path.display()))
    }
}

/// Every visual mesh of `robot` (described by the file at `urdf_path`) that
/// is not on disk, one per file name.
pub fn missing_meshes(urdf_path: &Path, robot: &urdf_rs::Robot) -> Vec<MissingMesh> {
    let mut missing: Vec<MissingMesh> = Vec::new();
    for link in &robot.links {
        for visual in &link.visual {
            if let urdf_rs::Geometry::Mesh { filename, .. } = &visual.geometry {
                if missing.iter().any(|m| &m.filename == filename) {
                    continue;
                }
                if let Err(reason) = resolve_mesh(urdf_path, filename) {
                    missing.push(MissingMesh {
                        link: link.name.clone(),
                        filename: filename.clone(),
                        reason,
                    });
                }
            }
        }
    }
    missing
}

/// The description at `path` as Rerun's URDF loader can draw it: the text
/// urdfdom reads (each `<geometry>` its first shape), every mesh found on
/// disk named by its absolute `file://` path (Rerun's loader looks for
/// `package://` only on `ROS_PACKAGE_PATH`; [`resolve_mesh`] also looks
/// beside the description), and each mesh that is not there left out and
/// named once.
pub fn description_for_viewer(path: &Path) -> Result<(String, Vec<MissingMesh>), RobotFileError> {
    let fail = |problem| RobotFileError {
        path: path.to_owned(),
        problem,
    };
    // Read and checked as every description is (size bound, UTF-8, urdf-rs).
    read_description(path)?;
    let text = std::fs::read_to_string(path).map_err(|e| fail(RobotFileProblem::Read(e)))?;
    let tolerant = as_urdfdom_reads(&text).map_err(fail)?;
    let mut root: xml::Element = tolerant.parse().map_err(|e: xml::BuilderError| {
        fail(RobotFileProblem::Malformed(first_line(&e.to_string())))
    })?;
    let mut missing: Vec<MissingMesh> = Vec::new();
    fn elements<'a>(children: &'a mut [xml::Xml], name: &'static str) -> Vec<&'a mut xml::Element> {
        children
            .iter_mut()
            .filter_map(move |c| match c {
                xml::Xml::ElementNode(e) if e.name == name => Some(e),
                _ => None,
            })
            .collect()
    }
    for link in elements(&mut root.children, "link") {
        let link_name = link
            .get_attribute("name", None)
            .unwrap_or_default()
            .to_owned();
        // A visual whose mesh is not on disk goes (an empty <geometry> is no URDF).
        link.children.retain_mut(|child| {
            let xml::Xml::ElementNode(visual) = child else {
                return true;
            };
            if visual.name != "visual" {
                return true;
            }
            for geometry in elements(&mut visual.children, "geometry") {
                for mesh in elements(&mut geometry.children, "mesh") {
                    let Some(filename) = mesh.get_attribute("filename", None).map(str::to_owned)
                    else {
                        continue;
                    };
                    match resolve_mesh(path, &filename) {
                        Ok(found) => {
                            let absolute = std::path::absolute(&found).unwrap_or(found);
                            mesh.set_attribute(
                                "filename".to_owned(),
                                None,
                                format!("file://{}", absolute.display()),
                            );
                        }
                        Err(reason) => {
                            if !missing.iter().any(|m| m.filename == filename) {
                                missing.push(MissingMesh {
                                    link: link_name.clone(),
                                    filename,
                                    reason,
                                });
                            }
                            return false;
                        }
                    }
                }
            }
            true
        });
    }
    Ok((format!("{root}"), missing))
}
