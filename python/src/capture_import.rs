//! `import_capture`: one raw recording — the person's capture or bag and
//! the robot's bag or log — into a session file, as `warpbench import` does.

use std::path::PathBuf;

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use warpbench::io::import::bag::PositionQuery;
use warpbench::io::import::robot_csv::RobotCsvSpec;
use warpbench::io::import::{
    HumanSpec, ImportRequest, MarkerRef, MetaSpec, RobotAxes, RobotSpec, import_session,
};
use warpbench::io::mcap::{Compression, write_session};
use warpbench::prep::shoulder::UpAxis;

use crate::errors::{CaptureImportError, chain_text};

/// A marker by label, or a fixed point `(x, y, z)` in the file's units.
#[derive(FromPyObject)]
pub enum Marker {
    Point((f64, f64, f64)),
    Label(String),
}

impl Marker {
    fn spec(self, name: &str) -> PyResult<MarkerRef> {
        match self {
            Marker::Point((x, y, z)) if [x, y, z].iter().all(|v| v.is_finite()) => {
                Ok(MarkerRef::Fixed([x, y, z]))
            }
            Marker::Point(_) => Err(PyValueError::new_err(format!(
                "{name}: a fixed point must be finite"
            ))),
            Marker::Label(label) => label
                .parse()
                .map_err(|e| PyValueError::new_err(format!("{name}: {e}"))),
        }
    }
}

/// Imports one recording into the session file `out` (written atomically;
/// an existing file only with `force`), as `warpbench import --human …
/// --robot … --out FILE.mcap` does; returns `out`.
///
/// `human` is a C3D, TRC, Motive CSV, Qualisys TSV or Nexus CSV capture or
/// a ROS 2 bag, told by its content; `hand` the hand marker(s) (several are
/// averaged), `shoulder` and `medial` the right shoulder and a medial point
/// (labels, or fixed `(x, y, z)` in the file's units), `up` the lab's up
/// axis. `robot` is a ROS 2 bag (`robot_topic`: PointStamped, PoseStamped,
/// TransformStamped, TFMessage or JointState) or a text log. The robot's
/// shoulder `robot_origin_m` is subtracted and `robot_axes` ("rep103": x
/// forward, y left) turned to the study frame. Arm lengths: given, else the
/// human's measured with `elbow`.
#[pyfunction]
#[pyo3(signature = (human, robot, out, *, subject, motion, viewing, shoulder, medial,
    hand = Vec::new(), elbow = None, up = "+z", human_topic = None, human_frame = None,
    rigid_body = None, robot_topic = None, robot_frame = None, robot_base = None,
    robot_joints = None, robot_links_m = (0.5, 0.321), robot_origin_m = (0.0, 0.0, 0.0),
    robot_axes = "rep103", human_arm_m = None, robot_arm_m = None, force = false))]
#[allow(clippy::too_many_arguments)]
pub fn import_capture(
    py: Python<'_>,
    human: PathBuf,
    robot: PathBuf,
    out: PathBuf,
    subject: String,
    motion: String,
    viewing: String,
    shoulder: Marker,
    medial: Marker,
    hand: Vec<String>,
    elbow: Option<String>,
    up: &str,
    human_topic: Option<String>,
    human_frame: Option<String>,
    rigid_body: Option<String>,
    robot_topic: Option<String>,
    robot_frame: Option<String>,
    robot_base: Option<String>,
    robot_joints: Option<(String, String)>,
    robot_links_m: (f64, f64),
    robot_origin_m: (f64, f64, f64),
    robot_axes: &str,
    human_arm_m: Option<f64>,
    robot_arm_m: Option<f64>,
    force: bool,
) -> PyResult<PathBuf> {
    if hand.is_empty() && human_topic.is_none() && rigid_body.is_none() {
        return Err(PyValueError::new_err(
            "hand: name the hand marker(s) (a rigid body: rigid_body=…; a bag: human_topic=…)",
        ));
    }
    let up: UpAxis = up
        .parse()
        .map_err(|e| PyValueError::new_err(format!("up: {e}")))?;
    let axes: RobotAxes = robot_axes
        .parse()
        .map_err(|e| PyValueError::new_err(format!("robot_axes: {e}")))?;
    let (l1, l2) = robot_links_m;
    if !(l1 > 0.0 && l2 > 0.0 && l1.is_finite() && l2.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "robot_links_m: ({l1}, {l2}); lengths must be positive"
        )));
    }
    if out.exists() && !force {
        return Err(CaptureImportError::new_err(format!(
            "{}: exists already (force=True overwrites it)",
            out.display()
        )));
    }
    let request = ImportRequest {
        human: HumanSpec {
            path: human,
            topic: human_topic,
            frame: human_frame,
            hand,
            rigid_body,
            rigid_body_offset_m: [0.0; 3],
            shoulder: shoulder.spec("shoulder")?,
            medial: medial.spec("medial")?,
            elbow,
            up,
        },
        robot: RobotSpec {
            path: robot,
            query: PositionQuery {
                topic: robot_topic.unwrap_or_default(),
                frame: robot_frame,
                base: robot_base,
                joints: robot_joints.map(|(a, b)| [a, b]),
                links_m: [l1, l2],
                chain: None,
            },
            csv: RobotCsvSpec::default(),
            origin_m: [robot_origin_m.0, robot_origin_m.1, robot_origin_m.2],
            axes,
        },
        meta: MetaSpec {
            subject,
            motion,
            viewing,
            human_arm_m,
            robot_arm_m,
        },
    };
    py.detach(|| {
        let session = import_session(&request).map_err(|e| chain_text(&e))?;
        write_session(&out, &session, Compression::Zstd).map_err(|e| chain_text(&e))
    })
    .map_err(CaptureImportError::new_err)?;
    Ok(out)
}
