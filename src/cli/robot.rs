//! `warpbench robot`: a robot's chain from its URDF — joints, types,
//! limits, the tip at home, the reach and the workspace — and its forward
//! (`--fk`) and inverse (`--ik`) kinematics. Also the chain flags every
//! command with `--urdf` takes.

use std::path::{Path, PathBuf};

use anyhow::{Result, bail};
use clap::Args;
use serde::Serialize;

use crate::fit::Point3;
use crate::robot::urdf::{Chain, ChainSpec, Drive, IkOptions, JointKind};

/// Which chain of a URDF: the flags `robot` and every `--urdf` command share.
#[derive(Clone, Debug, Default, Args)]
pub struct ChainArgs {
    /// The chain's first link [default: the description's root link].
    #[arg(long, value_name = "LINK")]
    pub base_link: Option<String>,
    /// The chain's last link [default: the end of the longest serial chain below the base].
    #[arg(long, value_name = "LINK")]
    pub tip_link: Option<String>,
    /// A tool point in the tip link's frame, metres.
    #[arg(
        long,
        value_name = "X,Y,Z",
        value_delimiter = ',',
        allow_hyphen_values = true
    )]
    pub tool_offset_m: Vec<f64>,
    /// The study frame's origin in the base frame, metres: the planar
    /// study's plane is horizontal through it [default: the first joint
    /// that moves the tip].
    #[arg(
        long,
        value_name = "X,Y,Z",
        value_delimiter = ',',
        allow_hyphen_values = true
    )]
    pub plane_origin_m: Vec<f64>,
}

impl ChainArgs {
    /// The chain these flags name.
    pub fn spec(&self) -> Result<ChainSpec> {
        let tool_offset_m = match self.tool_offset_m[..] {
            [] => [0.0; 3],
            [x, y, z] => [x, y, z],
            _ => bail!("--tool-offset-m takes three numbers, X,Y,Z"),
        };
        let plane_origin_m = match self.plane_origin_m[..] {
            [] => None,
            [x, y, z] => Some([x, y, z]),
            _ => bail!("--plane-origin-m takes three numbers, X,Y,Z"),
        };
        Ok(ChainSpec {
            base_link: self.base_link.clone(),
            tip_link: self.tip_link.clone(),
            tool_offset_m,
            plane_origin_m,
        })
    }

    /// The chain of the description in `urdf`.
    pub fn load(&self, urdf: &Path) -> Result<Chain> {
        Ok(crate::io::urdf::load_chain(urdf, &self.spec()?)?)
    }
}

/// The robot a loop drives: `--urdf` and its chain flags, else the built-in PR2.
#[derive(Debug, Args)]
pub struct RobotChoiceArgs {
    /// Drive this arm, from its URDF, instead of the built-in PR2 (the
    /// chain flags pick its base, tip and plane).
    #[arg(long, value_name = "FILE.urdf")]
    pub urdf: Option<PathBuf>,
    #[command(flatten)]
    pub chain: ChainArgs,
}

impl RobotChoiceArgs {
    /// The robot these flags name.
    pub fn robot(&self) -> Result<crate::robot::choice::Robot> {
        Ok(match &self.urdf {
            Some(urdf) => {
                crate::robot::choice::Robot::Chain(std::sync::Arc::new(self.chain.load(urdf)?))
            }
            None => crate::robot::choice::Robot::BuiltinPr2,
        })
    }
}

#[derive(Debug, Args)]
pub struct RobotArgs {
    /// The robot's description (URDF).
    pub file: PathBuf,
    #[command(flatten)]
    pub chain: ChainArgs,
    /// The tip's position for these joint values (radians, or metres for a
    /// prismatic joint), one per moving joint in chain order.
    #[arg(
        long,
        value_name = "Q1,Q2,…",
        value_delimiter = ',',
        allow_hyphen_values = true
    )]
    pub fk: Vec<f64>,
    /// The joint values that put the tip at X,Y,Z (metres, study frame: X
    /// right, Y forward, Z up from the first moving joint or --plane-origin-m),
    /// or why it cannot.
    #[arg(
        long,
        value_name = "X,Y,Z",
        value_delimiter = ',',
        allow_hyphen_values = true
    )]
    pub ik: Vec<f64>,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// One joint of `robot --json`.
#[derive(Serialize)]
struct JointRow<'a> {
    name: &'a str,
    #[serde(rename = "type")]
    kind: JointKind,
    parent: &'a str,
    child: &'a str,
    /// `[lower, upper]`, rad or m; null when continuous or fixed.
    limits: Option<[f64; 2]>,
    /// The joint it mimics, when a mimic joint.
    mimics: Option<&'a str>,
}

/// `robot --json`.
#[derive(Serialize)]
struct RobotReport<'a> {
    file: String,
    robot: &'a str,
    base_link: &'a str,
    tip_link: &'a str,
    tool_offset_m: [f64; 3],
    joints: Vec<JointRow<'a>>,
    /// The independent joint values, in the order `--fk` takes them.
    dofs: Vec<&'a str>,
    /// The study frame's origin (the first moving joint) in the base frame.
    study_origin_base_m: [f64; 3],
    home_tip_study_m: [f64; 3],
    home_tip_base_m: [f64; 3],
    /// The largest distance of the sampled workspace from the study origin.
    reach_m: f64,
    /// No configuration reaches farther than this (link lengths summed).
    reach_bound_m: f64,
    workspace_min_m: [f64; 3],
    workspace_max_m: [f64; 3],
    workspace_samples: usize,
    missing_meshes: Vec<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    fk: Option<FkReport>,
    #[serde(skip_serializing_if = "Option::is_none")]
    ik: Option<IkReport>,
}

#[derive(Serialize)]
struct FkReport {
    q: Vec<f64>,
    tip_study_m: [f64; 3],
    tip_base_m: [f64; 3],
}

#[derive(Serialize)]
struct IkReport {
    target_study_m: [f64; 3],
    reached: bool,
    q: Vec<f64>,
    residual_m: f64,
    /// Solver iterations over every start.
    iterations: usize,
    /// Why it is not reached; null when reached.
    limit: Option<String>,
}

fn array(p: Point3) -> [f64; 3] {
    [p.x, p.y, p.z]
}

/// `warpbench robot`.
pub(super) fn robot_command(args: &RobotArgs) -> Result<()> {
    let robot = crate::io::urdf::read_description(&args.file)?;
    let chain = Chain::from_description(&robot, &args.chain.spec()?)
        .map_err(|e| anyhow::anyhow!("{}: {e}", args.file.display()))?;
    let missing = crate::io::urdf::missing_meshes(&args.file, &robot);
    let fk = if args.fk.is_empty() {
        None
    } else {
        if args.fk.len() != chain.dof_count() {
            bail!(
                "--fk takes {} joint values ({}), got {}",
                chain.dof_count(),
                dof_names(&chain).join(", "),
                args.fk.len()
            );
        }
        if let Some(bad) = args.fk.iter().find(|q| !q.is_finite()) {
            bail!("--fk: {bad} is not a finite joint value");
        }
        let base = chain.tip_position_base(&args.fk);
        Some(FkReport {
            q: args.fk.clone(),
            tip_study_m: array(chain.study_frame.to_study(base)),
            tip_base_m: array(base),
        })
    };
    let ik = match args.ik[..] {
        [] => None,
        [x, y, z] => {
            let target = Point3::new(x, y, z);
            let options = IkOptions::default();
            let outcome = chain.reach_study(target, &chain.home(), &options);
            Some(IkReport {
                target_study_m: [x, y, z],
                reached: outcome.limit.is_none(),
                q: outcome.solution.q,
                residual_m: outcome.solution.residual_m,
                iterations: outcome.solution.iterations,
                limit: outcome.limit.map(|l| l.to_string()),
            })
        }
        _ => bail!("--ik takes three coordinates, X,Y,Z (metres)"),
    };
    let workspace = chain.workspace();
    let home_base = chain.tip_position_base(&chain.home());
    let report = RobotReport {
        file: args.file.display().to_string(),
        robot: &chain.robot_name,
        base_link: &chain.base_link,
        tip_link: &chain.tip_link,
        tool_offset_m: chain.tool_offset_m.into(),
        joints: chain
            .joints
            .iter()
            .map(|j| JointRow {
                name: &j.name,
                kind: j.kind,
                parent: &j.parent_link,
                child: &j.child_link,
                limits: j.limits,
                mimics: match j.drive {
                    Drive::Mimic { dof, .. } => Some(chain.dofs[dof].name.as_str()),
                    _ => None,
                },
            })
            .collect(),
        dofs: dof_names(&chain),
        study_origin_base_m: chain.study_frame.origin_base_m.into(),
        home_tip_study_m: array(chain.study_frame.to_study(home_base)),
        home_tip_base_m: array(home_base),
        reach_m: workspace.reach_m,
        reach_bound_m: chain.reach_bound_m(),
        workspace_min_m: workspace.min_m,
        workspace_max_m: workspace.max_m,
        workspace_samples: workspace.points_m.len(),
        missing_meshes: missing.iter().map(ToString::to_string).collect(),
        fk,
        ik,
    };
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print_table(&report);
    }
    match &report.ik {
        Some(IkReport {
            reached: false,
            limit: Some(limit),
            target_study_m: [x, y, z],
            ..
        }) => bail!("({x}, {y}, {z}) m cannot be reached: {limit}"),
        _ => Ok(()),
    }
}

fn dof_names(chain: &Chain) -> Vec<&str> {
    chain.dofs.iter().map(|d| d.name.as_str()).collect()
}

fn xyz([x, y, z]: [f64; 3]) -> String {
    format!("({x:.4}, {y:.4}, {z:.4}) m")
}

fn print_table(r: &RobotReport<'_>) {
    let moving = r.joints.iter().filter(|j| j.kind.moves()).count();
    println!(
        "{}: robot {:?}, chain {} → {}, {} joints ({} moving, {} independent)",
        r.file,
        r.robot,
        r.base_link,
        r.tip_link,
        r.joints.len(),
        moving,
        r.dofs.len()
    );
    let width = r
        .joints
        .iter()
        .map(|j| j.name.len())
        .max()
        .unwrap_or(5)
        .max(5);
    println!("  {:width$}  {:10}  limits", "joint", "type");
    for j in &r.joints {
        let unit = if j.kind == JointKind::Prismatic {
            "m"
        } else {
            "rad"
        };
        let limits = match (j.limits, j.kind) {
            (Some([lo, hi]), _) => format!("{:.4} … {:.4} {unit}", lo + 0.0, hi + 0.0),
            (None, JointKind::Continuous) => "none".to_owned(),
            (None, _) => String::new(),
        };
        let mimic = j
            .mimics
            .map(|m| format!(" (mimics {m})"))
            .unwrap_or_default();
        println!("  {:width$}  {:10}  {limits}{mimic}", j.name, j.kind.name());
    }
    if r.tool_offset_m != [0.0; 3] {
        println!("tool offset in {}: {}", r.tip_link, xyz(r.tool_offset_m));
    }
    println!(
        "study frame: X right, Y forward, Z up, at {} in {}",
        xyz(r.study_origin_base_m),
        r.base_link
    );
    println!(
        "tip at home: {} (base frame {})",
        xyz(r.home_tip_study_m),
        xyz(r.home_tip_base_m)
    );
    println!(
        "reach: {:.4} m over {} sampled configurations (no configuration beyond {:.4} m)",
        r.reach_m, r.workspace_samples, r.reach_bound_m
    );
    let [x0, y0, z0] = r.workspace_min_m;
    let [x1, y1, z1] = r.workspace_max_m;
    println!("workspace: x {x0:.4} … {x1:.4}, y {y0:.4} … {y1:.4}, z {z0:.4} … {z1:.4} m");
    for m in &r.missing_meshes {
        println!("note: {m}; the robot is drawn without it");
    }
    if let Some(fk) = &r.fk {
        println!(
            "fk: tip at {} (base frame {})",
            xyz(fk.tip_study_m),
            xyz(fk.tip_base_m)
        );
    }
    if let Some(ik) = &r.ik {
        let q: Vec<String> = r
            .dofs
            .iter()
            .zip(&ik.q)
            .map(|(name, q)| format!("{name}={q:.6}"))
            .collect();
        if ik.reached {
            println!(
                "ik: {} reached within {:.3} mm: {}",
                xyz(ik.target_study_m),
                ik.residual_m * 1e3,
                q.join(" ")
            );
        } else {
            println!(
                "ik: nearest found {:.1} mm away: {}",
                ik.residual_m * 1e3,
                q.join(" ")
            );
        }
    }
}
