//! The serial chain from a base link to a tip link of a robot's URDF
//! description: its joints in order with their origins, axes, kinds and
//! limits, and the independent joint values (degrees of freedom) that drive
//! them. Built once from the parsed description; every element it rejects is
//! named in its error.

use std::collections::{BTreeMap, BTreeSet};
use std::sync::OnceLock;

use nalgebra::{Rotation3, Unit, Vector3};

use super::study_frame::StudyFrame;
use super::workspace::Workspace;

/// What a joint does: URDF's joint types a serial arm can have.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum JointKind {
    /// Turns about its axis within `[lower, upper]` radians.
    Revolute,
    /// Turns about its axis without limits.
    Continuous,
    /// Slides along its axis within `[lower, upper]` metres.
    Prismatic,
    /// Does not move: its origin alone.
    Fixed,
}

impl JointKind {
    /// The URDF name of the type.
    pub fn name(self) -> &'static str {
        match self {
            Self::Revolute => "revolute",
            Self::Continuous => "continuous",
            Self::Prismatic => "prismatic",
            Self::Fixed => "fixed",
        }
    }

    /// True for the kinds that move.
    pub fn moves(self) -> bool {
        self != Self::Fixed
    }
}

/// Where a chain joint's value comes from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Drive {
    /// A fixed joint: no value.
    Fixed,
    /// Degree of freedom `dof` itself.
    Own { dof: usize },
    /// A mimic joint of a leader in the chain: `multiplier·q[dof] + offset`.
    Mimic {
        dof: usize,
        multiplier: f64,
        offset: f64,
    },
    /// A mimic joint whose leader is outside the chain: the leader is held at
    /// 0, so the joint stays at its `offset`.
    Held { offset: f64 },
}

/// One joint of the chain, base to tip.
#[derive(Clone, Debug)]
pub struct ChainJoint {
    pub name: String,
    pub kind: JointKind,
    pub parent_link: String,
    pub child_link: String,
    /// The joint frame in the parent link's frame: rotation `R(rpy)`.
    pub origin_rotation: Rotation3<f64>,
    /// The joint frame's origin in the parent link's frame, metres.
    pub origin_m: Vector3<f64>,
    /// The unit axis in the joint frame.
    pub axis: Unit<Vector3<f64>>,
    /// `[lower, upper]` (radians or metres) for revolute and prismatic
    /// joints; `None` for continuous and fixed ones.
    pub limits: Option<[f64; 2]>,
    pub drive: Drive,
}

/// An independent joint value of the chain: one entry of `q`.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Dof {
    /// The joint's name in the URDF (and in joint-state messages).
    pub name: String,
    pub kind: JointKind,
    /// `[lower, upper]`, radians or metres; `None` when continuous.
    pub limits: Option<[f64; 2]>,
}

impl Dof {
    /// The value clamped into the limits (continuous: unchanged).
    pub fn clamp(&self, value: f64) -> f64 {
        match self.limits {
            Some([lower, upper]) => value.clamp(lower, upper),
            None => value,
        }
    }

    /// The middle of the limits, or 0.
    pub fn middle(&self) -> f64 {
        self.limits
            .map_or(0.0, |[lower, upper]| 0.5 * (lower + upper))
    }

    /// The range sampled for this value: its limits, or `[−π, π]`.
    pub fn sampled_range(&self) -> [f64; 2] {
        self.limits
            .unwrap_or([-std::f64::consts::PI, std::f64::consts::PI])
    }
}

/// Which chain to take from a description.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ChainSpec {
    /// The chain's first link (default: the root link).
    pub base_link: Option<String>,
    /// The chain's last link (default: the end of the longest serial chain
    /// below the base, see [`Chain::from_description`]).
    pub tip_link: Option<String>,
    /// A tool point in the tip link's frame, metres.
    pub tool_offset_m: [f64; 3],
    /// The study frame's origin in the base frame, metres (the planar
    /// study's plane is horizontal through it); default: the first joint
    /// that moves the tip.
    pub plane_origin_m: Option<[f64; 3]>,
}

/// A description the chain cannot be built from, naming the element.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ChainError {
    #[error("the description has no link")]
    NoLinks,
    #[error("two links are named {link}")]
    DuplicateLink { link: String },
    #[error("two joints are named {joint}")]
    DuplicateJoint { joint: String },
    #[error("joint {joint}: its {role} link {link} is not in the description")]
    MissingLink {
        joint: String,
        role: &'static str,
        link: String,
    },
    #[error("link {link} is the child of two joints, {first} and {second}: the links form no tree")]
    TwoParents {
        link: String,
        first: String,
        second: String,
    },
    #[error("the joints form a cycle through link {link}")]
    Cycle { link: String },
    #[error("the description has {count} root links ({roots}): a robot has one")]
    SeveralRoots { count: usize, roots: String },
    #[error("there is no link named {link} (--{flag})")]
    UnknownLink { flag: &'static str, link: String },
    #[error("the tip link {tip} is not below the base link {base}")]
    TipNotBelowBase { base: String, tip: String },
    #[error("the chain from {base} to {tip} has no moving joint")]
    NoMovingJoint { base: String, tip: String },
    #[error(
        "below {link} the robot branches into equally long chains ({children}): name the tip with --tip-link"
    )]
    AmbiguousTip { link: String, children: String },
    #[error(
        "joint {joint} is {kind}: a serial arm's chain takes revolute, continuous, prismatic and fixed joints"
    )]
    UnsupportedJoint { joint: String, kind: &'static str },
    #[error("joint {joint}: its axis is zero")]
    ZeroAxis { joint: String },
    #[error("joint {joint}: {what} is not finite")]
    NotFinite { joint: String, what: &'static str },
    #[error("joint {joint}: its lower limit {lower} is above its upper limit {upper}")]
    InvertedLimits {
        joint: String,
        lower: f64,
        upper: f64,
    },
    #[error("joint {joint} mimics {leader}, which is not a joint of the description")]
    MissingLeader { joint: String, leader: String },
    #[error("joint {joint} mimics {leader}, itself a mimic joint")]
    MimicOfMimic { joint: String, leader: String },
    #[error("the tool offset is not finite")]
    ToolOffsetNotFinite,
    #[error("the plane's origin is not finite")]
    PlaneOriginNotFinite,
}

/// A serial chain of a robot, base link to tip link (plus a tool offset).
#[derive(Clone, Debug)]
pub struct Chain {
    /// The robot's name in its description.
    pub robot_name: String,
    pub base_link: String,
    pub tip_link: String,
    /// Every joint from the base to the tip, fixed ones included.
    pub joints: Vec<ChainJoint>,
    /// The independent joint values, in chain order.
    pub dofs: Vec<Dof>,
    /// A tool point in the tip link's frame, metres.
    pub tool_offset_m: Vector3<f64>,
    /// The study's frame on this robot.
    pub study_frame: StudyFrame,
    /// The description's file, when the chain was read from one: where its
    /// meshes are found from (`io::urdf::load_chain` sets it).
    pub description_path: Option<std::path::PathBuf>,
    workspace: OnceLock<Workspace>,
}

/// The description's tree: each link's parent joint, each link's child joints.
struct Tree<'a> {
    parent_of: BTreeMap<&'a str, &'a urdf_rs::Joint>,
    children_of: BTreeMap<&'a str, Vec<&'a urdf_rs::Joint>>,
    root: &'a str,
}

impl<'a> Tree<'a> {
    fn new(robot: &'a urdf_rs::Robot) -> Result<Self, ChainError> {
        let mut links = BTreeSet::new();
        for link in &robot.links {
            if !links.insert(link.name.as_str()) {
                return Err(ChainError::DuplicateLink {
                    link: link.name.clone(),
                });
            }
        }
        if links.is_empty() {
            return Err(ChainError::NoLinks);
        }
        let mut joint_names = BTreeSet::new();
        let mut parent_of: BTreeMap<&str, &urdf_rs::Joint> = BTreeMap::new();
        let mut children_of: BTreeMap<&str, Vec<&urdf_rs::Joint>> = BTreeMap::new();
        for joint in &robot.joints {
            if !joint_names.insert(joint.name.as_str()) {
                return Err(ChainError::DuplicateJoint {
                    joint: joint.name.clone(),
                });
            }
            for (role, link) in [("parent", &joint.parent.link), ("child", &joint.child.link)] {
                if !links.contains(link.as_str()) {
                    return Err(ChainError::MissingLink {
                        joint: joint.name.clone(),
                        role,
                        link: link.clone(),
                    });
                }
            }
            if let Some(first) = parent_of.insert(joint.child.link.as_str(), joint) {
                return Err(ChainError::TwoParents {
                    link: joint.child.link.clone(),
                    first: first.name.clone(),
                    second: joint.name.clone(),
                });
            }
            children_of
                .entry(joint.parent.link.as_str())
                .or_default()
                .push(joint);
        }
        let roots: Vec<&str> = links
            .iter()
            .copied()
            .filter(|l| !parent_of.contains_key(l))
            .collect();
        let root = match roots.as_slice() {
            [root] => *root,
            [] => {
                // Every link has a parent: the joints close a loop.
                let link = links.first().copied().unwrap_or_default();
                return Err(ChainError::Cycle {
                    link: link.to_owned(),
                });
            }
            _ => {
                // A loop apart from the tree leaves its links without a root
                // of their own; name it as a cycle where one exists.
                let tree = Self {
                    parent_of,
                    children_of,
                    root: roots[0],
                };
                for link in &links {
                    tree.path_to_root(link)?;
                }
                return Err(ChainError::SeveralRoots {
                    count: roots.len(),
                    roots: roots.join(", "),
                });
            }
        };
        let tree = Self {
            parent_of,
            children_of,
            root,
        };
        for link in &links {
            tree.path_to_root(link)?;
        }
        Ok(tree)
    }

    /// The joints from the root down to `link`, root first; a cycle is an error.
    fn path_to_root(&self, link: &str) -> Result<Vec<&'a urdf_rs::Joint>, ChainError> {
        let mut path = Vec::new();
        let mut at = link;
        while let Some(joint) = self.parent_of.get(at) {
            if path.len() > self.parent_of.len() {
                return Err(ChainError::Cycle {
                    link: link.to_owned(),
                });
            }
            path.push(*joint);
            at = joint.parent.link.as_str();
        }
        path.reverse();
        Ok(path)
    }

    /// The most moving joints on any path down from `link` (its own
    /// parent joint not counted).
    fn moving_depth(&self, link: &str, memo: &mut BTreeMap<String, usize>) -> usize {
        if let Some(&depth) = memo.get(link) {
            return depth;
        }
        let depth = self.children_of.get(link).map_or(0, |children| {
            children
                .iter()
                .map(|j| {
                    usize::from(j.joint_type != urdf_rs::JointType::Fixed)
                        + self.moving_depth(&j.child.link, memo)
                })
                .max()
                .unwrap_or(0)
        });
        memo.insert(link.to_owned(), depth);
        depth
    }

    /// The default tip below `base`: down each single child; where the tree
    /// branches, into the child whose subtree holds the most moving joints
    /// along one path, when that child is the only one with that many and it
    /// holds at least two (a gripper's jaw beside its tool frame is no arm);
    /// equally long arms are ambiguous.
    fn default_tip(&self, base: &'a str) -> Result<&'a str, ChainError> {
        let mut memo = BTreeMap::new();
        let mut at = base;
        loop {
            let Some(children) = self.children_of.get(at) else {
                return Ok(at);
            };
            if let [only] = children.as_slice() {
                at = only.child.link.as_str();
                continue;
            }
            let depths: Vec<usize> = children
                .iter()
                .map(|j| {
                    usize::from(j.joint_type != urdf_rs::JointType::Fixed)
                        + self.moving_depth(&j.child.link, &mut memo)
                })
                .collect();
            let best = depths.iter().copied().max().unwrap_or(0);
            let tied: Vec<&str> = children
                .iter()
                .zip(&depths)
                .filter(|&(_, &d)| d == best)
                .map(|(j, _)| j.child.link.as_str())
                .collect();
            if best < 2 {
                return Ok(at);
            }
            if let [next] = tied.as_slice() {
                at = next;
            } else {
                return Err(ChainError::AmbiguousTip {
                    link: at.to_owned(),
                    children: tied.join(", "),
                });
            }
        }
    }
}

/// `v` when all three are finite.
fn finite3(v: [f64; 3], joint: &str, what: &'static str) -> Result<Vector3<f64>, ChainError> {
    if v.iter().all(|c| c.is_finite()) {
        Ok(Vector3::from(v))
    } else {
        Err(ChainError::NotFinite {
            joint: joint.to_owned(),
            what,
        })
    }
}

impl Chain {
    /// The chain `spec` names in `robot`. The base defaults to the root
    /// link; the tip to the end of the longest serial chain below it: down
    /// each single child, and where the tree branches into the one child
    /// with the most moving joints below it (at least two; a tie is an
    /// error naming the branches).
    pub fn from_description(robot: &urdf_rs::Robot, spec: &ChainSpec) -> Result<Self, ChainError> {
        let tree = Tree::new(robot)?;
        let known = |flag: &'static str, link: &str| -> Result<(), ChainError> {
            if robot.links.iter().any(|l| l.name == link) {
                Ok(())
            } else {
                Err(ChainError::UnknownLink {
                    flag,
                    link: link.to_owned(),
                })
            }
        };
        let base: &str = match &spec.base_link {
            Some(base) => {
                known("base-link", base)?;
                base
            }
            None => tree.root,
        };
        let tip: &str = match &spec.tip_link {
            Some(tip) => {
                known("tip-link", tip)?;
                tip
            }
            None => tree.default_tip(base)?,
        };
        let path = tree.path_to_root(tip)?;
        let start = if base == tree.root {
            Some(0)
        } else {
            path.iter().position(|j| j.parent.link == base)
        };
        let Some(start) = start.filter(|_| base != tip) else {
            return Err(ChainError::TipNotBelowBase {
                base: base.to_owned(),
                tip: tip.to_owned(),
            });
        };
        let urdf_joints = &path[start..];
        let tool_offset_m = Vector3::from(spec.tool_offset_m);
        if !tool_offset_m.iter().all(|c| c.is_finite()) {
            return Err(ChainError::ToolOffsetNotFinite);
        }
        let (joints, dofs) = build_joints(robot, urdf_joints)?;
        if dofs.is_empty() {
            return Err(ChainError::NoMovingJoint {
                base: base.to_owned(),
                tip: tip.to_owned(),
            });
        }
        let study_frame = match spec.plane_origin_m {
            None => StudyFrame::of_joints(&joints),
            Some(origin) if origin.iter().all(|c| c.is_finite()) => StudyFrame {
                origin_base_m: Vector3::from(origin),
            },
            Some(_) => return Err(ChainError::PlaneOriginNotFinite),
        };
        Ok(Self {
            robot_name: robot.name.clone(),
            base_link: base.to_owned(),
            tip_link: tip.to_owned(),
            joints,
            dofs,
            tool_offset_m,
            study_frame,
            description_path: None,
            workspace: OnceLock::new(),
        })
    }

    /// The number of independent joint values.
    pub fn dof_count(&self) -> usize {
        self.dofs.len()
    }

    /// The joint values of the home configuration: each 0 clamped into its limits.
    pub fn home(&self) -> Vec<f64> {
        self.dofs.iter().map(|d| d.clamp(0.0)).collect()
    }

    /// The index in `q` of the joint named `name`, if it is a degree of freedom.
    pub fn dof_index(&self, name: &str) -> Option<usize> {
        self.dofs.iter().position(|d| d.name == name)
    }

    /// The reachable workspace, sampled on first use and kept.
    pub fn workspace(&self) -> &Workspace {
        self.workspace.get_or_init(|| Workspace::sample(self))
    }

    /// An upper bound on the distance from the study frame's origin the tip
    /// can reach, metres: the sum of the lengths between successive joint
    /// origins to the tool point, plus every prismatic joint's travel.
    pub fn reach_bound_m(&self) -> f64 {
        let mut bound = 0.0;
        let mut first_moving = false;
        for joint in &self.joints {
            if first_moving {
                bound += joint.origin_m.norm();
            }
            if joint.kind.moves() && !matches!(joint.drive, Drive::Held { .. }) {
                first_moving = true;
            }
            if let (JointKind::Prismatic, Some([lower, upper])) = (joint.kind, joint.limits) {
                bound += lower.abs().max(upper.abs());
            }
        }
        bound + self.tool_offset_m.norm()
    }
}

/// The chain joints of `path` and the degrees of freedom they make.
fn build_joints(
    robot: &urdf_rs::Robot,
    path: &[&urdf_rs::Joint],
) -> Result<(Vec<ChainJoint>, Vec<Dof>), ChainError> {
    let mut joints = Vec::with_capacity(path.len());
    let mut dofs: Vec<Dof> = Vec::new();
    // Leaders first (in chain order): a mimic joint may come before its
    // leader in the chain.
    for joint in path.iter().filter(|j| j.mimic.is_none()) {
        if let Some(kind) = moving_kind(joint)? {
            dofs.push(Dof {
                name: joint.name.clone(),
                kind,
                limits: limits(joint, kind)?,
            });
        }
    }
    for joint in path {
        let name = joint.name.as_str();
        let kind = moving_kind(joint)?.unwrap_or(JointKind::Fixed);
        let xyz = finite3(joint.origin.xyz.0, name, "its origin xyz")?;
        let rpy = finite3(joint.origin.rpy.0, name, "its origin rpy")?;
        let axis_raw = finite3(joint.axis.xyz.0, name, "its axis")?;
        let axis = if kind.moves() {
            Unit::try_new(axis_raw, 1e-12).ok_or_else(|| ChainError::ZeroAxis {
                joint: name.to_owned(),
            })?
        } else {
            Unit::try_new(axis_raw, 1e-12).unwrap_or_else(Vector3::x_axis)
        };
        let drive = match (&joint.mimic, kind.moves()) {
            (_, false) => Drive::Fixed,
            (None, true) => Drive::Own {
                dof: dofs.iter().position(|d| d.name == name).unwrap_or_default(),
            },
            (Some(mimic), true) => {
                let multiplier = mimic.multiplier.unwrap_or(1.0);
                let offset = mimic.offset.unwrap_or(0.0);
                if !(multiplier.is_finite() && offset.is_finite()) {
                    return Err(ChainError::NotFinite {
                        joint: name.to_owned(),
                        what: "its mimic multiplier or offset",
                    });
                }
                let Some(leader) = robot.joints.iter().find(|j| j.name == mimic.joint) else {
                    return Err(ChainError::MissingLeader {
                        joint: name.to_owned(),
                        leader: mimic.joint.clone(),
                    });
                };
                if leader.mimic.is_some() {
                    return Err(ChainError::MimicOfMimic {
                        joint: name.to_owned(),
                        leader: mimic.joint.clone(),
                    });
                }
                match dofs.iter().position(|d| d.name == mimic.joint) {
                    Some(dof) => Drive::Mimic {
                        dof,
                        multiplier,
                        offset,
                    },
                    None => Drive::Held { offset },
                }
            }
        };
        joints.push(ChainJoint {
            name: name.to_owned(),
            kind,
            parent_link: joint.parent.link.clone(),
            child_link: joint.child.link.clone(),
            origin_rotation: Rotation3::from_euler_angles(rpy.x, rpy.y, rpy.z),
            origin_m: xyz,
            axis,
            limits: if matches!(kind, JointKind::Revolute | JointKind::Prismatic) {
                limits(joint, kind)?
            } else {
                None
            },
            drive,
        });
    }
    Ok((joints, dofs))
}

/// The joint's kind when it moves, `None` when fixed; an error for the
/// kinds a serial arm's chain cannot take.
fn moving_kind(joint: &urdf_rs::Joint) -> Result<Option<JointKind>, ChainError> {
    use urdf_rs::JointType as T;
    let unsupported = |kind| {
        Err(ChainError::UnsupportedJoint {
            joint: joint.name.clone(),
            kind,
        })
    };
    match joint.joint_type {
        T::Revolute => Ok(Some(JointKind::Revolute)),
        T::Continuous => Ok(Some(JointKind::Continuous)),
        T::Prismatic => Ok(Some(JointKind::Prismatic)),
        T::Fixed => Ok(None),
        T::Floating => unsupported("floating"),
        T::Planar => unsupported("planar"),
        T::Spherical => unsupported("spherical"),
    }
}

/// The limits of a revolute or prismatic joint, checked.
fn limits(joint: &urdf_rs::Joint, kind: JointKind) -> Result<Option<[f64; 2]>, ChainError> {
    if !matches!(kind, JointKind::Revolute | JointKind::Prismatic) {
        return Ok(None);
    }
    let (lower, upper) = (joint.limit.lower, joint.limit.upper);
    if !(lower.is_finite() && upper.is_finite()) {
        return Err(ChainError::NotFinite {
            joint: joint.name.clone(),
            what: "a limit",
        });
    }
    if lower > upper {
        return Err(ChainError::InvertedLimits {
            joint: joint.name.clone(),
            lower,
            upper,
        });
    }
    Ok(Some([lower, upper]))
}
