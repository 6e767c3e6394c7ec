//! A [`RigidBodyModel`] from a URDF file, parsed by `urdf-rs`.
//!
//! The movable joints (revolute, continuous, prismatic) are taken in the
//! file's tree order: depth first from the root link, a link's joints in the
//! order the file lists them (Pinocchio's order). A fixed joint merges its
//! child link's inertia into the body it hangs from. Floating, planar and
//! spherical joints and mimic joints are refused; meshes and every other
//! visual or collision element are ignored.

use super::spatial::{rpy, Inertia, Transform};
use super::{standard_gravity, Joint, JointKind, JointLimits, RigidBodyModel, MAX_JOINTS};
use nalgebra::{Matrix3, Vector3};
use std::collections::HashMap;
use std::path::Path;
use urdf_rs::JointType;

/// Why a URDF file gives no model: every message starts `FILE:` (and the line
/// of the element at fault where it can be found).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{at}: {problem}")]
pub struct UrdfError {
    /// `FILE` or `FILE:LINE`.
    pub at: String,
    /// What is wrong.
    pub problem: UrdfProblem,
}

/// What is wrong with a URDF file.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum UrdfProblem {
    /// The file cannot be read.
    #[error("cannot read the file: {0}")]
    Read(String),
    /// The file is not a URDF robot.
    #[error("not a URDF robot description: {0}")]
    Parse(String),
    /// A joint of a kind the model does not support.
    #[error(
        "joint `{joint}`: type `{kind}` is refused: only revolute, continuous, prismatic and \
         fixed joints on a fixed base are modelled"
    )]
    JointType {
        /// The joint.
        joint: String,
        /// Its type.
        kind: &'static str,
    },
    /// A mimic joint.
    #[error(
        "joint `{joint}`: a mimic joint (of `{of}`) is refused: its position is tied to \
         another joint's, which a model of independent joints cannot hold (remove its \
         <mimic> element to make it an independent joint)"
    )]
    Mimic {
        /// The joint.
        joint: String,
        /// The joint it mimics.
        of: String,
    },
    /// A joint names a link the file does not have.
    #[error("joint `{joint}`: its {role} link `{link}` is not in the file")]
    UnknownLink {
        /// The joint.
        joint: String,
        /// `parent` or `child`.
        role: &'static str,
        /// The missing link.
        link: String,
    },
    /// A link is the child of two joints.
    #[error("link `{link}` is the child of two joints, `{first}` and `{second}`: not a tree")]
    TwoParents {
        /// The link.
        link: String,
        /// The first joint.
        first: String,
        /// The second joint.
        second: String,
    },
    /// No link, or several, without a parent joint.
    #[error(
        "the file has {count} root links (links no joint has as child): a tree has one{names}"
    )]
    Roots {
        /// How many.
        count: usize,
        /// Their names, when there are some.
        names: String,
    },
    /// A link the root does not reach (a cycle).
    #[error("link `{0}` is not reached from the root link: the joints form a cycle")]
    Unreached(String),
    /// No movable joint.
    #[error("the robot has no movable joint (revolute, continuous or prismatic)")]
    NoJoint,
    /// A joint axis of zero length or not finite.
    #[error("joint `{joint}`: axis {axis:?} has no direction")]
    Axis {
        /// The joint.
        joint: String,
        /// The axis.
        axis: [f64; 3],
    },
    /// A value that must be finite (and for some, not negative).
    #[error("{element} `{name}`: {key} = {value} must be {rule}")]
    Value {
        /// `link` or `joint`.
        element: &'static str,
        /// Its name.
        name: String,
        /// The attribute.
        key: &'static str,
        /// Its value.
        value: f64,
        /// `finite` or `finite and not negative`.
        rule: &'static str,
    },
    /// More movable joints than a model holds.
    #[error("the robot has {0} movable joints; esosmc models at most {MAX_JOINTS}")]
    TooManyJoints(usize),
    /// A joint that moves no mass: its mass matrix is singular.
    #[error(
        "joint `{0}` moves no mass (the links it carries have no mass or no inertia about \
         its axis): the mass matrix is singular"
    )]
    Massless(String),
}

impl RigidBodyModel {
    /// The model of the URDF file at `path`, under standard gravity.
    pub fn from_urdf_file(path: &Path) -> Result<RigidBodyModel, UrdfError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| UrdfError {
            at: file.clone(),
            problem: UrdfProblem::Read(e.to_string()),
        })?;
        RigidBodyModel::from_urdf_str(&text, &file)
    }

    /// The model of URDF text; `file` names it in messages.
    pub fn from_urdf_str(text: &str, file: &str) -> Result<RigidBodyModel, UrdfError> {
        let robot = urdf_rs::read_from_string(text).map_err(|e| UrdfError {
            at: file.to_string(),
            problem: UrdfProblem::Parse(one_line(&e.to_string())),
        })?;
        let at = |element: &str, name: &str| match line_of(text, element, name) {
            Some(line) => format!("{file}:{line}"),
            None => file.to_string(),
        };
        let model = Builder::new(&robot)
            .build()
            .map_err(|(element, name, problem)| UrdfError {
                at: at(element, &name),
                problem,
            })?;
        model.check_masses().map_err(|joint| UrdfError {
            at: at("joint", &joint),
            problem: UrdfProblem::Massless(joint),
        })?;
        Ok(model)
    }

    /// `Err(name)` of the first joint whose mass-matrix diagonal at `q = 0`
    /// is not positive.
    fn check_masses(&self) -> Result<(), String> {
        let n = self.dof();
        let mut ws = self.workspace();
        let mut m = vec![0.0; n * n];
        let q = vec![0.0; n];
        if self.crba(&mut ws, &q, &mut m).is_err() {
            return Ok(());
        }
        let largest = (0..n).fold(0.0_f64, |a, i| a.max(m[i * n + i]));
        let singular = |d: f64| d.is_nan() || d <= 1e-12 * largest;
        match (0..n).find(|&i| singular(m[i * n + i])) {
            Some(i) => Err(self.joints[i].name.clone()),
            None => Ok(()),
        }
    }
}

/// `text` on one line: its lines joined by spaces.
fn one_line(text: &str) -> String {
    text.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// The 1-based line of the `<element … name="NAME"` tag in `text` (the
/// name on the tag's line or up to three lines below it).
fn line_of(text: &str, element: &str, name: &str) -> Option<usize> {
    let open = format!("<{element}");
    let quoted = [format!("name=\"{name}\""), format!("name='{name}'")];
    let lines: Vec<&str> = text.lines().collect();
    let named = |l: &str| quoted.iter().any(|q| l.contains(q.as_str()));
    lines.iter().enumerate().find_map(|(i, l)| {
        let tag = l.contains(&open) && !l.contains(&format!("{open}_"));
        let within = lines.get(i..(i + 4).min(lines.len()))?;
        let closes = |k: usize| within[..k].iter().all(|w| !w.contains('>'));
        let found = (0..within.len()).find(|&k| named(within[k]) && closes(k));
        (tag && found.is_some()).then_some(i + 1)
    })
}

/// A problem of the element (`link`/`joint`) named.
type Fault = (&'static str, String, UrdfProblem);

/// Where a link's frame sits in the frame of the body it belongs to:
/// `x_body = pos + rot x_link`.
#[derive(Clone, Copy)]
struct Placement {
    rot: Matrix3<f64>,
    pos: Vector3<f64>,
}

/// The depth-first walk that turns a URDF tree into movable joints.
struct Builder<'a> {
    robot: &'a urdf_rs::Robot,
    /// Joint indices (into `robot.joints`) by parent link, in file order.
    children: HashMap<&'a str, Vec<usize>>,
    joints: Vec<Joint>,
    reached: usize,
}

impl<'a> Builder<'a> {
    fn new(robot: &'a urdf_rs::Robot) -> Self {
        let mut children: HashMap<&str, Vec<usize>> = HashMap::new();
        for (k, j) in robot.joints.iter().enumerate() {
            children.entry(j.parent.link.as_str()).or_default().push(k);
        }
        Builder {
            robot,
            children,
            joints: Vec::new(),
            reached: 0,
        }
    }

    fn build(mut self) -> Result<RigidBodyModel, Fault> {
        let root = self.root()?;
        let start = Placement {
            rot: Matrix3::identity(),
            pos: Vector3::zeros(),
        };
        self.walk(root, None, start)?;
        if self.reached < self.robot.links.len() {
            let reached = self.reached_links(root);
            if let Some(l) = self
                .robot
                .links
                .iter()
                .find(|l| !reached.contains(&l.name.as_str()))
            {
                return Err((
                    "link",
                    l.name.clone(),
                    UrdfProblem::Unreached(l.name.clone()),
                ));
            }
        }
        if self.joints.is_empty() {
            return Err(("robot", String::new(), UrdfProblem::NoJoint));
        }
        if self.joints.len() > MAX_JOINTS {
            let problem = UrdfProblem::TooManyJoints(self.joints.len());
            return Err(("robot", String::new(), problem));
        }
        Ok(RigidBodyModel {
            name: self.robot.name.clone(),
            joints: self.joints,
            gravity: standard_gravity(),
        })
    }

    /// The one root link, after checking every joint's links and types.
    fn root(&self) -> Result<&'a str, Fault> {
        let links: HashMap<&str, ()> = self
            .robot
            .links
            .iter()
            .map(|l| (l.name.as_str(), ()))
            .collect();
        let mut parent_of: HashMap<&str, &str> = HashMap::new();
        for j in &self.robot.joints {
            check_joint(j)?;
            for (role, link) in [("parent", &j.parent.link), ("child", &j.child.link)] {
                if !links.contains_key(link.as_str()) {
                    let problem = UrdfProblem::UnknownLink {
                        joint: j.name.clone(),
                        role,
                        link: link.clone(),
                    };
                    return Err(("joint", j.name.clone(), problem));
                }
            }
            if let Some(first) = parent_of.insert(&j.child.link, &j.name) {
                let problem = UrdfProblem::TwoParents {
                    link: j.child.link.clone(),
                    first: first.to_string(),
                    second: j.name.clone(),
                };
                return Err(("joint", j.name.clone(), problem));
            }
        }
        let roots: Vec<&str> = self
            .robot
            .links
            .iter()
            .map(|l| l.name.as_str())
            .filter(|l| !parent_of.contains_key(l))
            .collect();
        match roots.as_slice() {
            [one] => Ok(one),
            _ => {
                let names = if roots.is_empty() {
                    String::new()
                } else {
                    format!(": {}", roots.join(", "))
                };
                let problem = UrdfProblem::Roots {
                    count: roots.len(),
                    names,
                };
                Err(("robot", String::new(), problem))
            }
        }
    }

    /// The names of the links reached from `root`.
    fn reached_links(&self, root: &'a str) -> Vec<&'a str> {
        let mut out = vec![root];
        let mut k = 0;
        while k < out.len() {
            for &j in self.children.get(out[k]).map_or(&[][..], |v| v.as_slice()) {
                out.push(self.robot.joints[j].child.link.as_str());
            }
            k += 1;
        }
        out
    }

    /// Visits `link`, placed at `at` in the frame of body `owner` (`None`:
    /// the fixed base), and the joints below it.
    fn walk(&mut self, link: &'a str, owner: Option<usize>, at: Placement) -> Result<(), Fault> {
        self.reached += 1;
        if self.reached > self.robot.links.len() {
            return Err((
                "link",
                link.to_string(),
                UrdfProblem::Unreached(link.to_string()),
            ));
        }
        if let (Some(body), Some(l)) = (owner, self.link(link)) {
            let inertia = link_inertia(l)?;
            let moved = inertia.moved(&at.rot, &at.pos);
            self.joints[body].inertia = self.joints[body].inertia.plus(&moved);
        }
        let below = self.children.get(link).cloned().unwrap_or_default();
        for k in below {
            let j = &self.robot.joints[k];
            let origin = rpy(j.origin.rpy.0);
            let frame = Placement {
                rot: at.rot * origin,
                pos: at.pos + at.rot * Vector3::from(j.origin.xyz.0),
            };
            let child = j.child.link.as_str();
            match movable_kind(&j.joint_type) {
                None => self.walk(child, owner, frame)?,
                Some(kind) => {
                    self.joints.push(new_joint(j, kind, owner, &frame)?);
                    let identity = Placement {
                        rot: Matrix3::identity(),
                        pos: Vector3::zeros(),
                    };
                    self.walk(child, Some(self.joints.len() - 1), identity)?;
                }
            }
        }
        Ok(())
    }

    /// The link named `name` (every joint's links were checked by `root`).
    fn link(&self, name: &str) -> Option<&'a urdf_rs::Link> {
        let robot: &'a urdf_rs::Robot = self.robot;
        robot.links.iter().find(|l| l.name == name)
    }
}

/// `Some(kind)` for a movable joint, `None` for a fixed one (others were
/// refused by [`check_joint`]).
fn movable_kind(t: &JointType) -> Option<JointKind> {
    match t {
        JointType::Revolute => Some(JointKind::Revolute),
        JointType::Continuous => Some(JointKind::Continuous),
        JointType::Prismatic => Some(JointKind::Prismatic),
        _ => None,
    }
}

/// Refuses the joint types and mimic joints the model does not hold.
fn check_joint(j: &urdf_rs::Joint) -> Result<(), Fault> {
    let refused = match j.joint_type {
        JointType::Floating => Some("floating"),
        JointType::Planar => Some("planar"),
        JointType::Spherical => Some("spherical"),
        _ => None,
    };
    if let Some(kind) = refused {
        let problem = UrdfProblem::JointType {
            joint: j.name.clone(),
            kind,
        };
        return Err(("joint", j.name.clone(), problem));
    }
    if let Some(m) = &j.mimic {
        let problem = UrdfProblem::Mimic {
            joint: j.name.clone(),
            of: m.joint.clone(),
        };
        return Err(("joint", j.name.clone(), problem));
    }
    Ok(())
}

/// A value that must be finite (`non_negative`: and not below zero).
fn checked(
    element: &'static str,
    name: &str,
    key: &'static str,
    value: f64,
    non_negative: bool,
) -> Result<f64, Fault> {
    if value.is_finite() && (!non_negative || value >= 0.0) {
        return Ok(value);
    }
    let rule = if non_negative {
        "finite and not negative"
    } else {
        "finite"
    };
    let problem = UrdfProblem::Value {
        element,
        name: name.to_string(),
        key,
        value,
        rule,
    };
    Err((element, name.to_string(), problem))
}

/// A link's inertia in its own frame.
fn link_inertia(link: &urdf_rs::Link) -> Result<Inertia, Fault> {
    let i = &link.inertial;
    let name = link.name.as_str();
    let mass = checked("link", name, "mass", i.mass.value, true)?;
    let t = &i.inertia;
    let entries = [
        ("ixx", t.ixx),
        ("ixy", t.ixy),
        ("ixz", t.ixz),
        ("iyy", t.iyy),
        ("iyz", t.iyz),
        ("izz", t.izz),
    ];
    for (key, v) in entries {
        checked("link", name, key, v, false)?;
    }
    let tensor = Matrix3::new(
        t.ixx, t.ixy, t.ixz, t.ixy, t.iyy, t.iyz, t.ixz, t.iyz, t.izz,
    );
    let r = rpy(i.origin.rpy.0);
    let com = Vector3::from(i.origin.xyz.0);
    Ok(Inertia::from_com(mass, com, r * tensor * r.transpose()))
}

/// The movable joint `j` hanging from body `owner`, its frame at `frame`.
fn new_joint(
    j: &urdf_rs::Joint,
    kind: JointKind,
    owner: Option<usize>,
    frame: &Placement,
) -> Result<Joint, Fault> {
    let name = j.name.as_str();
    let axis = Vector3::from(j.axis.xyz.0);
    let norm = axis.norm();
    if !(norm.is_finite() && norm > 0.0) {
        let problem = UrdfProblem::Axis {
            joint: j.name.clone(),
            axis: j.axis.xyz.0,
        };
        return Err(("joint", j.name.clone(), problem));
    }
    let (damping, friction) = match &j.dynamics {
        Some(d) => (
            checked("joint", name, "damping", d.damping, true)?,
            checked("joint", name, "friction", d.friction, true)?,
        ),
        None => (0.0, 0.0),
    };
    let lim = &j.limit;
    let bounded = kind != JointKind::Continuous;
    let lower = checked("joint", name, "lower", lim.lower, false)?;
    let upper = checked("joint", name, "upper", lim.upper, false)?;
    let effort = checked("joint", name, "effort", lim.effort, true)?;
    let velocity = checked("joint", name, "velocity", lim.velocity, true)?;
    let limits = JointLimits {
        lower: bounded.then_some(lower),
        upper: bounded.then_some(upper),
        effort: (effort > 0.0).then_some(effort),
        velocity: (velocity > 0.0).then_some(velocity),
    };
    let tree = Transform {
        rot: frame.rot.transpose(),
        pos: frame.pos,
    };
    let mut joint = Joint::new(name, kind, owner, tree, axis);
    joint.limits = limits;
    joint.damping = damping;
    joint.friction = friction;
    Ok(joint)
}
