//! `joints`: each entry read into a [`JointSpec`], the joint's motions in kinematic order
//! (its fixed placement, then the motions of its kind), each a fixed amount or a
//! coordinate named in the file. The coordinates are created later; `tree` lowers the
//! motions into frames.

use super::DofKind;
use super::builder::{Builder, Scope, scalar_text};
use crate::diagnostics::{ModelError, closest, list};
use crate::geometry::Mat3;
use crate::schema::{Fields, Formula, Name};
use crate::symbolic::Expr;
use crate::yaml::{self, Yaml};

/// Every field a joint entry may have (kinds take the common ones and their own, see
/// [`JointKind::fields`]).
const JOINT_FIELDS: &[&str] = &[
    "name",
    "kind",
    "parent",
    "child",
    "origin",
    "rotation",
    "at",
    "follow",
    "axis",
    "coordinate",
    "coordinates",
    "motions",
    "spring",
    "damper",
    "rest",
    "speeds",
    "parametrization",
    "velocity",
];
/// The fields of every kind of joint.
const COMMON_FIELDS: &[&str] = &[
    "name", "kind", "parent", "child", "origin", "rotation", "at", "follow",
];
/// The DOF keys of a compliant joint, in kinematic order: translations along x, y, z,
/// then rotations about x, y, z.
const COMPLIANT_DOFS: &[&str] = &["sx", "sy", "sz", "ax", "ay", "az"];
/// The fields of a motion of a custom joint (`rotate: {…}`, `translate: {…}`).
const MOTION_FIELDS: &[&str] = &[
    "axis",
    "coordinate",
    "angle",
    "distance",
    "spring",
    "damper",
    "rest",
];

/// The kind of a joint, as written in its `kind` field.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum JointKind {
    /// One rotation about `axis` (default `z`).
    Revolute,
    /// One translation along `axis`.
    Prismatic,
    /// Three body-fixed rotations about x, y, z.
    Gimbal,
    /// Three translations, then three body-fixed rotations about x, y, z.
    Free,
    /// Any subset of the six motions of `Free`, named by DOF key.
    Compliant,
    /// No motion: the child is welded by `origin` and `rotation`.
    Fixed,
    /// The motions listed under `motions`.
    Custom,
}

impl JointKind {
    /// Every kind, in the order messages list them.
    pub(super) const ALL: [JointKind; 7] = [
        JointKind::Revolute,
        JointKind::Prismatic,
        JointKind::Gimbal,
        JointKind::Free,
        JointKind::Compliant,
        JointKind::Fixed,
        JointKind::Custom,
    ];

    /// The name written in `kind`.
    pub(super) fn name(self) -> &'static str {
        match self {
            JointKind::Revolute => "revolute",
            JointKind::Prismatic => "prismatic",
            JointKind::Gimbal => "gimbal",
            JointKind::Free => "free",
            JointKind::Compliant => "compliant",
            JointKind::Fixed => "fixed",
            JointKind::Custom => "custom",
        }
    }

    /// The kind named `text`.
    pub(super) fn from_name(text: &str) -> Option<JointKind> {
        JointKind::ALL.into_iter().find(|k| k.name() == text)
    }

    /// The fields this kind takes besides the common ones.
    pub(super) fn fields(self) -> &'static [&'static str] {
        match self {
            JointKind::Revolute | JointKind::Prismatic => {
                &["axis", "coordinate", "spring", "damper", "rest"]
            }
            JointKind::Gimbal => &[
                "coordinates",
                "spring",
                "damper",
                "speeds",
                "parametrization",
            ],
            JointKind::Free => &[
                "coordinates",
                "spring",
                "damper",
                "speeds",
                "parametrization",
                "velocity",
            ],
            JointKind::Compliant => &["coordinates", "spring", "damper"],
            JointKind::Custom => &["motions"],
            JointKind::Fixed => &[],
        }
    }
}

/// One motion of a joint before lowering into frames.
pub(super) struct MotionSpec {
    pub(super) kind: DofKind,
    pub(super) axis: [f64; 3],
    /// For an axis of parameter formulas: the rotation taking `axis` (±z) to it; the
    /// motion happens between this rotation and its transpose.
    pub(super) turned: Option<Mat3>,
    /// A fixed amount, or a coordinate (by name) with its spring, damper and rest.
    pub(super) amount: Amount,
}

#[allow(clippy::large_enum_variant, reason = "a handful per model, built once")]
pub(super) enum Amount {
    Fixed(Expr),
    Coord {
        name: Name,
        spring: Option<Formula>,
        damper: Option<Formula>,
        rest: Option<Formula>,
    },
}

impl MotionSpec {
    /// The coordinate name of the motion, if it is a degree of freedom.
    pub(super) fn coordinate(&self) -> Option<&Name> {
        match &self.amount {
            Amount::Coord { name, .. } => Some(name),
            Amount::Fixed(_) => None,
        }
    }
}

/// A joint as read.
pub(super) struct JointSpec {
    pub(super) name: Name,
    pub(super) parent: Name,
    pub(super) child: Name,
    pub(super) motions: Vec<MotionSpec>,
    /// Order of the joint's coordinates in the model, when not the motion order.
    pub(super) coord_order: Option<Vec<String>>,
    /// Where on a beam parent it is mounted, as written.
    pub(super) mount: MountSpec,
    /// The rotation of a gimbal or free joint when it has speeds of its own (after the
    /// translations of `motions`).
    pub(super) spin: Option<SpinSpec>,
}

/// The rotation of a gimbal or free joint with body angular velocities as its speeds:
/// three X-Y-Z angles or a unit quaternion as coordinates.
pub(super) struct SpinSpec {
    /// The rotation's coordinates (3 angles or 4 quaternion components, `e0` first).
    pub(super) coords: Vec<Name>,
    /// For a free joint with `velocity: body`: its translations' coordinates and the
    /// names of the speeds (the child origin's velocity in the child frame).
    pub(super) lin: Vec<Name>,
    pub(super) lin_speeds: Vec<Name>,
    /// The names of the three speeds (angular velocity along the child's x, y, z).
    pub(super) speeds: Vec<Name>,
    pub(super) quaternion: bool,
    /// The rotational damper, `-c u` on each speed.
    pub(super) damper: Option<Formula>,
}

/// `at` and `follow` of a joint (they apply to a joint whose parent is a beam).
pub(super) struct MountSpec {
    /// The abscissa as written, with its path.
    pub(super) at: Option<(Yaml, String)>,
    /// `follow` as read (default `true`), with its value's location when written.
    pub(super) follow: bool,
    pub(super) follow_at: Option<(Yaml, String)>,
}

/// The joints of a model as read.
pub(super) struct Joints {
    /// The entries that could be read, in file order.
    pub(super) specs: Vec<JointSpec>,
    /// How many entries the file has.
    pub(super) written: usize,
}

/// `joints`: every entry, each name once.
pub(super) fn read_joints(b: &mut Builder, top: &Fields<'_>) -> Joints {
    let items: Vec<Yaml> = top
        .get("joints")
        .and_then(|y| b.r.list(y, "joints"))
        .map(<[Yaml]>::to_vec)
        .unwrap_or_default();
    let mut specs: Vec<JointSpec> = Vec::new();
    for (i, item) in items.iter().enumerate() {
        let Some(spec) = read_joint(b, item, &format!("joints[{i}]")) else {
            continue;
        };
        if let Some(first) = specs.iter().find(|j| j.name.text == spec.name.text) {
            b.err(
                ModelError::new(
                    format!("joint `{}` is defined twice", spec.name.text),
                    Some(spec.name.span.clone()),
                    spec.name.path.clone(),
                )
                .label("second definition")
                .also(first.name.span.clone(), "first definition"),
            );
        }
        specs.push(spec);
    }
    Joints {
        specs,
        written: items.len(),
    }
}

/// One joint entry: its names, kind, placement and motions.
fn read_joint(b: &mut Builder, item: &Yaml, path: &str) -> Option<JointSpec> {
    let f = b.r.map(
        item,
        path,
        JOINT_FIELDS,
        &["name", "kind", "parent", "child"],
    )?;
    let name = b.r.name(f.get("name")?, &f.path("name"))?;
    let kind = b.r.name(f.get("kind")?, &f.path("kind"))?;
    let parent = b.r.name(f.get("parent")?, &f.path("parent"))?;
    let child = b.r.name(f.get("child")?, &f.path("child"))?;
    let kind = joint_kind(b, &kind)?;
    check_kind_fields(b, &f, kind);
    let mut motions = placement(b, &f);
    let mut entry = JointEntry {
        spin: None,
        f: &f,
        item,
        name: &name,
        kind,
        rest: f.get("rest").and_then(|y| b.r.formula(y, &f.path("rest"))),
    };
    let (dofs, coord_order) = entry.motions(b)?;
    motions.extend(dofs);
    let spin = entry.spin.take();
    let mount = MountSpec {
        at: f.get("at").map(|y| (y.clone(), f.path("at"))),
        follow: follow(b, &f)?,
        follow_at: f.get("follow").map(|y| (y.clone(), f.path("follow"))),
    };
    Some(JointSpec {
        name,
        parent,
        child,
        motions,
        coord_order,
        mount,
        spin,
    })
}

/// `follow`: `true` (the default) or `false`.
fn follow(b: &mut Builder, f: &Fields<'_>) -> Option<bool> {
    let Some(y) = f.get("follow") else {
        return Some(true);
    };
    match b.r.text(y, &f.path("follow"))?.as_str() {
        "true" => Some(true),
        "false" => Some(false),
        t => {
            b.err(
                ModelError::new(
                    format!("`follow` is `true` or `false`, found `{t}`"),
                    Some(y.span.clone()),
                    f.path("follow"),
                )
                .label("expected `true` or `false`"),
            );
            None
        }
    }
}

/// The kind written `kind`, or an error listing the kinds.
fn joint_kind(b: &mut Builder, kind: &Name) -> Option<JointKind> {
    if let Some(k) = JointKind::from_name(&kind.text) {
        return Some(k);
    }
    let kinds: Vec<&str> = JointKind::ALL.iter().map(|k| k.name()).collect();
    let help = match closest(&kind.text, kinds.iter().copied()) {
        Some(c) => format!("did you mean `{c}`? kinds: {}", list(&kinds)),
        None => format!("kinds: {}", list(&kinds)),
    };
    b.err(
        ModelError::new(
            format!("unknown joint kind `{}`", kind.text),
            Some(kind.span.clone()),
            kind.path.clone(),
        )
        .label("unknown kind")
        .help(help),
    );
    None
}

/// Reports the fields that the joint's kind does not use.
fn check_kind_fields(b: &mut Builder, f: &Fields<'_>, kind: JointKind) {
    let allowed = kind.fields();
    for (k, kn, _) in f.entries() {
        if COMMON_FIELDS.contains(k) || allowed.contains(k) {
            continue;
        }
        b.err(
            ModelError::new(
                format!("field `{k}` does not apply to a `{}` joint", kind.name()),
                Some(kn.span.clone()),
                f.path(k),
            )
            .label("not used by this kind")
            .help(format!(
                "fields of a `{}` joint: `name`, `kind`, `parent`, `child`, `origin`, `rotation`, `at`, `follow`{}",
                kind.name(),
                if allowed.is_empty() {
                    String::new()
                } else {
                    format!(", {}", list(allowed))
                }
            )),
        );
    }
}

/// The unit vector along axis `i` (0, 1, 2).
fn unit_axis(i: usize) -> [f64; 3] {
    let mut axis = [0.0; 3];
    axis[i] = 1.0;
    axis
}

/// The joint's fixed placement in its parent: `origin` (one translation per non-zero
/// component), then the `rotation` entries in order.
fn placement(b: &mut Builder, f: &Fields<'_>) -> Vec<MotionSpec> {
    let mut motions = Vec::new();
    if let Some(y) = f.get("origin")
        && let Some(v) = b.vec3(y, &f.path("origin"), Scope::Params)
    {
        for (i, e) in v.iter().enumerate() {
            if !b.arena.is_zero(*e) {
                motions.push(MotionSpec {
                    turned: None,
                    kind: DofKind::Translation,
                    axis: unit_axis(i),
                    amount: Amount::Fixed(*e),
                });
            }
        }
    }
    if let Some(y) = f.get("rotation")
        && let Some(items) = b.r.list(y, &f.path("rotation"))
    {
        for (i, it) in items.iter().enumerate() {
            let p = format!("{}[{i}]", f.path("rotation"));
            let Some(rf) = b.r.map(it, &p, &["axis", "angle"], &["axis", "angle"]) else {
                continue;
            };
            let axis = rf.get("axis").and_then(|y| b.axis(y, &rf.path("axis")));
            let angle = rf
                .get("angle")
                .and_then(|y| b.r.formula(y, &rf.path("angle")))
                .and_then(|fa| b.value(&fa, Scope::Params));
            if let (Some(axis), Some(angle)) = (axis, angle) {
                motions.push(MotionSpec {
                    turned: None,
                    kind: DofKind::Rotation,
                    axis,
                    amount: Amount::Fixed(angle),
                });
            }
        }
    }
    motions
}

/// A joint entry whose kind is known, as its kind's motions are read.
struct JointEntry<'f, 'y> {
    f: &'f Fields<'y>,
    item: &'y Yaml,
    name: &'f Name,
    kind: JointKind,
    /// `rest`, read for every kind (only the single-DOF kinds use it).
    rest: Option<Formula>,
    /// The rotation with speeds of its own, once read.
    spin: Option<SpinSpec>,
}

impl JointEntry<'_, '_> {
    /// The motions of the joint's kind, and the order of its coordinates when it is not
    /// the motion order.
    fn motions(&mut self, b: &mut Builder) -> Option<(Vec<MotionSpec>, Option<Vec<String>>)> {
        if matches!(self.kind, JointKind::Gimbal | JointKind::Free)
            && let Some(spin) = self.rotation_kind(b)?
        {
            return self.spin_motions(b, spin);
        }
        let motions = match self.kind {
            JointKind::Revolute => {
                vec![self.single(b, DofKind::Rotation, Some([0.0, 0.0, 1.0]))?]
            }
            JointKind::Prismatic => vec![self.single(b, DofKind::Translation, None)?],
            JointKind::Gimbal => self
                .names_list(b, 3)?
                .into_iter()
                .enumerate()
                .map(|(i, n)| self.dof(b, DofKind::Rotation, i, n))
                .collect(),
            JointKind::Free => self
                .names_list(b, 6)?
                .into_iter()
                .enumerate()
                .map(|(i, n)| self.dof(b, six_dof_kind(i), i % 3, n))
                .collect(),
            JointKind::Compliant => return self.compliant(b),
            JointKind::Fixed => Vec::new(),
            JointKind::Custom => self.custom(b)?,
        };
        self.refuse_unused_springs(b, &motions, false);
        Some((motions, None))
    }

    /// How a gimbal or free joint's rotation is described: `None` for the default (X-Y-Z
    /// angles, their rates as speeds), else `Some(quaternion)` for body angular
    /// velocities as speeds, of X-Y-Z angles or of a unit quaternion.
    fn rotation_kind(&self, b: &mut Builder) -> Option<Option<bool>> {
        let f = self.f;
        let quaternion = match f.get("parametrization") {
            None => false,
            Some(y) => match b.r.text(y, &f.path("parametrization"))?.as_str() {
                "euler" => false,
                "quaternion" => true,
                t => {
                    b.err(
                        ModelError::new(
                            format!("`parametrization` is `euler` or `quaternion`, found `{t}`"),
                            Some(y.span.clone()),
                            f.path("parametrization"),
                        )
                        .label("unknown parametrization"),
                    );
                    return None;
                }
            },
        };
        let body = match f.get("speeds") {
            // Body velocity speeds come with body angular speeds.
            None => quaternion || f.get("velocity").is_some(),
            Some(y) => match &y.value {
                yaml::Value::Seq(_) => true,
                _ => match b.r.text(y, &f.path("speeds"))?.as_str() {
                    "body" => true,
                    "rates" if quaternion => {
                        b.err(
                            ModelError::new(
                                "a quaternion's speeds are the body angular velocities, not its rates",
                                Some(y.span.clone()),
                                f.path("speeds"),
                            )
                            .label("four rates for three degrees of freedom")
                            .help("leave `speeds` out, or write `speeds: body`"),
                        );
                        return None;
                    }
                    "rates" => false,
                    t => {
                        b.err(
                            ModelError::new(
                                format!(
                                    "`speeds` is `rates`, `body` or a list of three names, found `{t}`"
                                ),
                                Some(y.span.clone()),
                                f.path("speeds"),
                            )
                            .label("unknown speeds"),
                        );
                        return None;
                    }
                },
            },
        };
        Some(body.then_some(quaternion))
    }

    /// The motions of a gimbal or free joint whose rotation has body angular velocities
    /// as speeds: the translations of a free joint as usual, the rotation kept apart in
    /// `self.spin`.
    fn spin_motions(
        &mut self,
        b: &mut Builder,
        quaternion: bool,
    ) -> Option<(Vec<MotionSpec>, Option<Vec<String>>)> {
        let f = self.f;
        let n_rot = if quaternion { 4 } else { 3 };
        let n_lin = if self.kind == JointKind::Free { 3 } else { 0 };
        let mut names = self.names_list(b, n_lin + n_rot)?;
        let rot_names = names.split_off(n_lin);
        let lin_speeds = self.velocity(b)?;
        let (motions, lin): (Vec<MotionSpec>, Vec<Name>) = if lin_speeds.is_empty() {
            let m = (names.into_iter().enumerate())
                .map(|(i, n)| self.dof(b, DofKind::Translation, i, n))
                .collect();
            (m, Vec::new())
        } else {
            if let Some(spring) = self.spring_of(b, "spring", DofKind::Translation) {
                b.err(
                    ModelError::new(
                        format!(
                            "joint `{}`: a spring on translations with body velocities as speeds is not supported",
                            self.name.text
                        ),
                        Some(spring.span.clone()),
                        spring.path.clone(),
                    )
                    .label("no spring law for these translations")
                    .help("use a `bushing` between the two bodies (see `forces`)"),
                );
            }
            (Vec::new(), names)
        };
        if let Some(spring) = self.spring_of(b, "spring", DofKind::Rotation) {
            b.err(
                ModelError::new(
                    format!(
                        "joint `{}`: a spring on a rotation with body angular velocities as speeds is not supported",
                        self.name.text
                    ),
                    Some(spring.span.clone()),
                    spring.path.clone(),
                )
                .label("no spring law for this rotation")
                .help("use a `bushing` between the two bodies (see `forces`), or Euler-angle rates as speeds"),
            );
        }
        let speeds = match f.get("speeds") {
            Some(y) if matches!(y.value, yaml::Value::Seq(_)) => {
                let items = b.r.list(y, &f.path("speeds"))?;
                if items.len() != 3 {
                    b.err(ModelError::new(
                        format!("a rotation has 3 speeds, found {}", items.len()),
                        Some(y.span.clone()),
                        f.path("speeds"),
                    ));
                    return None;
                }
                (items.iter().enumerate())
                    .map(|(i, it)| b.r.name(it, &format!("{}[{i}]", f.path("speeds"))))
                    .collect::<Option<Vec<Name>>>()?
            }
            y => ["wx", "wy", "wz"]
                .iter()
                .map(|c| Name {
                    text: format!("{}_{c}", self.name.text),
                    span: y.map_or(self.name.span.clone(), |y| y.span.clone()),
                    path: f.path("speeds"),
                })
                .collect(),
        };
        self.spin = Some(SpinSpec {
            coords: rot_names,
            lin,
            lin_speeds,
            speeds,
            quaternion,
            damper: self.spring_of(b, "damper", DofKind::Rotation),
        });
        self.refuse_unused_springs(b, &motions, true);
        Some((motions, None))
    }

    /// `velocity` of a free joint: absent (the translations' rates are their speeds), `body`
    /// (the child origin's velocity in the child frame, speeds `<joint>_vx`, …) or a list
    /// of the three speeds' names. The names, or none.
    fn velocity(&self, b: &mut Builder) -> Option<Vec<Name>> {
        let f = self.f;
        let Some(y) = f.get("velocity") else {
            return Some(Vec::new());
        };
        let p = f.path("velocity");
        if let yaml::Value::Seq(items) = &y.value {
            if items.len() != 3 {
                b.err(ModelError::new(
                    format!(
                        "a free joint's velocity has 3 speeds, found {}",
                        items.len()
                    ),
                    Some(y.span.clone()),
                    p,
                ));
                return None;
            }
            return (items.iter().enumerate())
                .map(|(i, it)| b.r.name(it, &format!("{p}[{i}]")))
                .collect();
        }
        match b.r.text(y, &p)?.as_str() {
            "body" => Some(
                ["vx", "vy", "vz"]
                    .iter()
                    .map(|c| Name {
                        text: format!("{}_{c}", self.name.text),
                        span: y.span.clone(),
                        path: p.clone(),
                    })
                    .collect(),
            ),
            "rates" => Some(Vec::new()),
            t => {
                b.err(
                    ModelError::new(
                        format!(
                            "`velocity` is `rates`, `body` or a list of three names, found `{t}`"
                        ),
                        Some(y.span.clone()),
                        p,
                    )
                    .label("unknown velocity"),
                );
                None
            }
        }
    }

    /// A `spring` or `damper` entry `rotation` or `translation` that no coordinate of the
    /// joint takes (a `rotation` spring on a prismatic joint) is an error: it would be
    /// dropped without a word.
    fn refuse_unused_springs(&self, b: &mut Builder, motions: &[MotionSpec], spin: bool) {
        for key in ["spring", "damper"] {
            let Some(y) = self.f.get(key) else { continue };
            let yaml::Value::Map(entries) = &y.value else {
                continue;
            };
            for (k, _) in entries {
                let yaml::Value::Scalar { text, .. } = &k.value else {
                    continue;
                };
                let kind = match text.as_str() {
                    "rotation" => DofKind::Rotation,
                    "translation" => DofKind::Translation,
                    _ => continue,
                };
                let taken = (spin && kind == DofKind::Rotation)
                    || motions
                        .iter()
                        .any(|m| m.kind == kind && matches!(m.amount, Amount::Coord { .. }));
                if !taken {
                    let what = if kind == DofKind::Rotation {
                        "rotational"
                    } else {
                        "translational"
                    };
                    b.err(
                        ModelError::new(
                            format!(
                                "`{key}.{text}` of joint `{}` acts on nothing: the joint has no {what} coordinate",
                                self.name.text
                            ),
                            Some(k.span.clone()),
                            format!("{}.{text}", self.f.path(key)),
                        )
                        .label("unused")
                        .help(format!("remove `{text}` from `{key}`")),
                    );
                }
            }
        }
    }

    /// The spring (or damper, by `key`) of a DOF of kind `dof`: one formula, or the
    /// `rotation`/`translation` entry of a mapping.
    fn spring_of(&self, b: &mut Builder, key: &str, dof: DofKind) -> Option<Formula> {
        let y = self.f.get(key)?;
        let p = self.f.path(key);
        if let yaml::Value::Map(_) = &y.value {
            let m = b.r.map(y, &p, &["rotation", "translation"], &[])?;
            let sub = if dof == DofKind::Rotation {
                "rotation"
            } else {
                "translation"
            };
            m.get(sub).and_then(|z| b.r.formula(z, &m.path(sub)))
        } else {
            b.r.formula(y, &p)
        }
    }

    /// The one motion of a revolute or prismatic joint: `axis` (or the default) and
    /// `coordinate`, with its spring, damper and rest.
    fn single(
        &self,
        b: &mut Builder,
        kind: DofKind,
        default_axis: Option<[f64; 3]>,
    ) -> Option<MotionSpec> {
        let f = self.f;
        let (axis, turned) = match (f.get("axis"), default_axis) {
            (Some(y), _) => b.joint_axis(y, &f.path("axis"))?,
            (None, Some(a)) => (a, None),
            (None, None) => {
                b.err(ModelError::new(
                    format!("joint `{}` needs an `axis`", self.name.text),
                    Some(self.item.span.start..self.item.span.start + 1),
                    f.path("axis"),
                ));
                return None;
            }
        };
        let Some(cy) = f.get("coordinate") else {
            b.err(
                ModelError::new(
                    format!("joint `{}` needs a `coordinate` name", self.name.text),
                    Some(self.name.span.clone()),
                    f.path("coordinate"),
                )
                .label("no coordinate"),
            );
            return None;
        };
        let cname = b.r.name(cy, &f.path("coordinate"))?;
        Some(MotionSpec {
            kind,
            axis,
            turned,
            amount: Amount::Coord {
                name: cname,
                spring: self.spring_of(b, "spring", kind),
                damper: self.spring_of(b, "damper", kind),
                rest: self.rest.clone(),
            },
        })
    }

    /// `coordinates` as a list of exactly `n` names.
    fn names_list(&self, b: &mut Builder, n: usize) -> Option<Vec<Name>> {
        let f = self.f;
        let Some(y) = f.get("coordinates") else {
            b.err(ModelError::new(
                format!("joint `{}` needs `coordinates` ({n} names)", self.name.text),
                Some(self.name.span.clone()),
                f.path("coordinates"),
            ));
            return None;
        };
        let items = b.r.list(y, &f.path("coordinates"))?;
        if items.len() != n {
            b.err(ModelError::new(
                format!(
                    "a `{}` joint has {n} coordinates, found {}",
                    self.kind.name(),
                    items.len()
                ),
                Some(y.span.clone()),
                f.path("coordinates"),
            ));
            return None;
        }
        items
            .iter()
            .enumerate()
            .map(|(i, it)| b.r.name(it, &format!("{}[{i}]", f.path("coordinates"))))
            .collect()
    }

    /// A DOF of kind `kind` along body axis `axis`, coordinate `n`, rest 0.
    fn dof(&self, b: &mut Builder, kind: DofKind, axis: usize, n: Name) -> MotionSpec {
        MotionSpec {
            turned: None,
            kind,
            axis: unit_axis(axis),
            amount: Amount::Coord {
                name: n,
                spring: self.spring_of(b, "spring", kind),
                damper: self.spring_of(b, "damper", kind),
                rest: None,
            },
        }
    }

    /// A compliant joint: `coordinates` maps DOF keys to names. The motions follow the
    /// kinematic order of [`COMPLIANT_DOFS`]; the coordinates take the order written.
    fn compliant(&self, b: &mut Builder) -> Option<(Vec<MotionSpec>, Option<Vec<String>>)> {
        let f = self.f;
        let Some(y) = f.get("coordinates") else {
            b.err(ModelError::new(format!("compliant joint `{}` needs `coordinates`: a mapping from its free DOFs (`sx` `sy` `sz` `ax` `ay` `az`) to coordinate names", self.name.text), Some(self.name.span.clone()), f.path("coordinates")));
            return None;
        };
        let m = b.r.map(y, &f.path("coordinates"), COMPLIANT_DOFS, &[])?;
        if m.entries().is_empty() {
            b.err(
                ModelError::new(
                    format!("compliant joint `{}` has no free DOF", self.name.text),
                    Some(y.span.clone()),
                    f.path("coordinates"),
                )
                .help("list at least one of `sx` `sy` `sz` `ax` `ay` `az`, or use kind `fixed`"),
            );
        }
        let mut motions = Vec::new();
        for (i, d) in COMPLIANT_DOFS.iter().enumerate() {
            if let Some(v) = m.get(d)
                && let Some(n) = b.r.name(v, &m.path(d))
            {
                motions.push(self.dof(b, six_dof_kind(i), i % 3, n));
            }
        }
        let written: Vec<String> = m
            .entries()
            .iter()
            .filter_map(|(_, _, v)| scalar_text(v))
            .collect();
        Some((motions, Some(written)))
    }

    /// A custom joint: the entries of `motions`, in order.
    fn custom(&self, b: &mut Builder) -> Option<Vec<MotionSpec>> {
        let f = self.f;
        let Some(y) = f.get("motions") else {
            b.err(ModelError::new(
                format!("custom joint `{}` needs `motions`", self.name.text),
                Some(self.name.span.clone()),
                f.path("motions"),
            ));
            return None;
        };
        let items = b.r.list(y, &f.path("motions"))?;
        let mut motions = Vec::new();
        for (i, it) in items.iter().enumerate() {
            if let Some(m) = read_motion(b, it, &format!("{}[{i}]", f.path("motions"))) {
                motions.extend(m);
            }
        }
        Some(motions)
    }
}

/// The kind of motion `i` of the six of a free joint: translations first.
fn six_dof_kind(i: usize) -> DofKind {
    if i < 3 {
        DofKind::Translation
    } else {
        DofKind::Rotation
    }
}

/// One entry of a custom joint's `motions`: exactly one of `translate` or `rotate`.
fn read_motion(b: &mut Builder, it: &Yaml, path: &str) -> Option<Vec<MotionSpec>> {
    let m = b.r.map(it, path, &["translate", "rotate"], &[])?;
    let written = matches!(&it.value, yaml::Value::Map(v) if !v.is_empty());
    if m.entries().is_empty() && written {
        return None; // the unknown key is reported already
    }
    if m.entries().len() != 1 {
        b.err(ModelError::new(
            "a motion is exactly one of `translate` or `rotate`",
            Some(it.span.clone()),
            path,
        ));
        return None;
    }
    let (key, _, v) = m.entries()[0];
    let kind = if key == "translate" {
        DofKind::Translation
    } else {
        DofKind::Rotation
    };
    let p = m.path(key);
    if kind == DofKind::Translation && matches!(v.value, yaml::Value::Seq(_)) {
        return fixed_offset(b, v, &p);
    }
    axis_motion(b, v, &p, key, kind).map(|m| vec![m])
}

/// `translate: [x, y, z]`: a fixed offset, one motion per non-zero component.
fn fixed_offset(b: &mut Builder, v: &Yaml, p: &str) -> Option<Vec<MotionSpec>> {
    let off = b.vec3(v, p, Scope::Params)?;
    let motions = (0..3)
        .filter(|&i| !b.arena.is_zero(off[i]))
        .map(|i| MotionSpec {
            turned: None,
            kind: DofKind::Translation,
            axis: unit_axis(i),
            amount: Amount::Fixed(off[i]),
        })
        .collect();
    Some(motions)
}

/// `rotate: {axis, …}` or `translate: {axis, …}`: a degree of freedom (`coordinate`) or
/// a fixed motion (`angle`, `distance`).
fn axis_motion(b: &mut Builder, v: &Yaml, p: &str, key: &str, kind: DofKind) -> Option<MotionSpec> {
    let f = b.r.map(v, p, MOTION_FIELDS, &["axis"])?;
    let axis = b.axis(f.get("axis")?, &f.path("axis"))?;
    let amount_key = if kind == DofKind::Translation {
        "distance"
    } else {
        "angle"
    };
    if kind == DofKind::Translation && f.get("angle").is_some()
        || kind == DofKind::Rotation && f.get("distance").is_some()
    {
        b.err(ModelError::new(
            format!("use `{amount_key}` for a `{key}` motion"),
            Some(v.span.clone()),
            p,
        ));
        return None;
    }
    let amount = match (f.get("coordinate"), f.get(amount_key)) {
        (Some(c), None) => Amount::Coord {
            name: b.r.name(c, &f.path("coordinate"))?,
            spring: f
                .get("spring")
                .and_then(|y| b.r.formula(y, &f.path("spring"))),
            damper: f
                .get("damper")
                .and_then(|y| b.r.formula(y, &f.path("damper"))),
            rest: f.get("rest").and_then(|y| b.r.formula(y, &f.path("rest"))),
        },
        (None, Some(a)) => {
            for k in ["spring", "damper", "rest"] {
                if f.get(k).is_some() {
                    b.err(ModelError::new(format!("`{k}` needs a degree of freedom: a fixed motion has no coordinate to act on"), Some(v.span.clone()), f.path(k)));
                }
            }
            let fa = b.r.formula(a, &f.path(amount_key))?;
            Amount::Fixed(b.value(&fa, Scope::Params)?)
        }
        _ => {
            b.err(ModelError::new(format!("a `{key}` motion needs exactly one of `coordinate` (a degree of freedom) or `{amount_key}` (a fixed motion)"), Some(v.span.clone()), p));
            return None;
        }
    };
    Some(MotionSpec {
        kind,
        axis,
        turned: None,
        amount,
    })
}

#[cfg(test)]
mod tests {
    use super::super::{DofKind, load_err, load_ok};
    use super::{COMMON_FIELDS, JOINT_FIELDS, JointKind};

    /// One body `b` on a joint to the ground written `joint` (a flow mapping's fields).
    fn on_ground(joint: &str) -> String {
        format!(
            "bodies:\n  - {{name: b, mass: 1, inertia: [1, 1, 1]}}\n\
             joints:\n  - {{name: j, parent: ground, child: b, {joint}}}\n"
        )
    }

    #[test]
    fn kinds_are_read_by_their_names() {
        for k in JointKind::ALL {
            assert_eq!(JointKind::from_name(k.name()), Some(k));
        }
        assert_eq!(JointKind::from_name("Revolute"), None);
        let err = match crate::model::load(&on_ground("kind: revolut, coordinate: q"), "test.yaml")
        {
            Ok(_) => panic!("accepted"),
            Err(e) => e.errors[0].clone(),
        };
        assert_eq!(err.message, "unknown joint kind `revolut`");
        assert_eq!(err.path.as_deref(), Some("joints[0].kind"));
        assert_eq!(
            err.help.as_deref(),
            Some(
                "did you mean `revolute`? kinds: `revolute`, `prismatic`, `gimbal`, `free`, `compliant`, `fixed`, `custom`"
            )
        );
    }

    #[test]
    fn the_joint_fields_are_the_common_ones_and_those_of_the_kinds() {
        let mut union: Vec<&str> = COMMON_FIELDS.to_vec();
        for k in JointKind::ALL {
            for f in k.fields() {
                if !union.contains(f) {
                    union.push(f);
                }
            }
        }
        let mut all = JOINT_FIELDS.to_vec();
        all.sort_unstable();
        union.sort_unstable();
        assert_eq!(all, union);
    }

    #[test]
    fn a_field_of_another_kind_is_refused() {
        let err = load_err(&on_ground("kind: fixed, axis: x"));
        assert!(
            err.contains("field `axis` does not apply to a `fixed` joint"),
            "{err}"
        );
        let err = load_err(&on_ground("kind: gimbal, coordinates: [a, c, d], rest: 1"));
        assert!(
            err.contains("field `rest` does not apply to a `gimbal` joint"),
            "{err}"
        );
    }

    #[test]
    fn a_revolute_joint_is_one_frame_turning_about_its_axis() {
        let m = load_ok(&on_ground("kind: revolute, axis: -x, coordinate: q"));
        assert_eq!(m.frames.len(), 2, "the ground's and the joint's");
        let f = &m.frames[1];
        let dof = f.dof.as_ref().expect("a degree of freedom");
        assert_eq!(
            (dof.kind, dof.axis, dof.coord),
            (DofKind::Rotation, [-1.0, 0.0, 0.0], 0)
        );
        assert_eq!((f.parent, f.body, f.joint), (0, Some(1), Some(0)));
        assert_eq!(m.bodies[1].frame, 1);
        assert_eq!(m.coords[0].name, "q");
        // Without `axis`, a revolute joint turns about z.
        let m = load_ok(&on_ground("kind: revolute, coordinate: q"));
        assert_eq!(
            m.frames[1].dof.as_ref().map(|d| d.axis),
            Some([0.0, 0.0, 1.0])
        );
    }

    #[test]
    fn a_free_joint_is_three_translations_then_three_rotations() {
        let m = load_ok(&on_ground("kind: free, coordinates: [x, y, z, a, c, d]"));
        let names: Vec<&str> = m.coords.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(names, ["x", "y", "z", "a", "c", "d"]);
        assert_eq!(m.frames.len(), 7);
        let unit = |i: usize| {
            let mut v = [0.0; 3];
            v[i] = 1.0;
            v
        };
        for (i, f) in m.frames[1..].iter().enumerate() {
            let dof = f.dof.as_ref().expect("every frame a DOF");
            let kind = if i < 3 {
                DofKind::Translation
            } else {
                DofKind::Rotation
            };
            assert_eq!((dof.kind, dof.axis, dof.coord), (kind, unit(i % 3), i));
            assert_eq!(f.parent, i, "a chain");
        }
        assert_eq!(m.bodies[1].frame, 6);
        let err = load_err(&on_ground("kind: free, coordinates: [x, y, z]"));
        assert!(
            err.contains("a `free` joint has 6 coordinates, found 3"),
            "{err}"
        );
    }

    #[test]
    fn a_compliant_joint_moves_in_kinematic_order_with_coordinates_as_written() {
        let m = load_ok(&on_ground("kind: compliant, coordinates: {az: th, sx: s}"));
        let names: Vec<&str> = m.coords.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(names, ["th", "s"]);
        let dofs: Vec<(DofKind, usize)> = m.frames[1..]
            .iter()
            .filter_map(|f| f.dof.as_ref().map(|d| (d.kind, d.coord)))
            .collect();
        assert_eq!(dofs, [(DofKind::Translation, 1), (DofKind::Rotation, 0)]);
    }

    #[test]
    fn a_custom_joint_reads_its_motions_in_order() {
        let m = load_ok(&on_ground(
            "kind: custom, motions: [{rotate: {axis: y, angle: 0.5}}, {translate: {axis: x, coordinate: s, spring: 2}}, {rotate: {axis: z, coordinate: th}}]",
        ));
        let dofs: Vec<(DofKind, [f64; 3])> = m
            .frames
            .iter()
            .filter_map(|f| f.dof.as_ref().map(|d| (d.kind, d.axis)))
            .collect();
        assert_eq!(
            dofs,
            [
                (DofKind::Translation, [1.0, 0.0, 0.0]),
                (DofKind::Rotation, [0.0, 0.0, 1.0])
            ]
        );
        assert_eq!(m.springs.len(), 1);
        let err = load_err(&on_ground(
            "kind: custom, motions: [{rotate: {axis: z, angle: 1, coordinate: q}}]",
        ));
        assert!(
            err.contains("a `rotate` motion needs exactly one of `coordinate`"),
            "{err}"
        );
    }
}
