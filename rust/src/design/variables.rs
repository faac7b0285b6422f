//! Named design variables with absolute bounds over a base parameter set.
//!
//! A variable is one of
//! - a benchmark parameter by its name (`w`, `lam`, `mB`, `IHxz`, ...): its value
//!   is the parameter's, set as it is, nothing else moved;
//! - a geometric quantity of [`super::geometry::GEOMETRY_NAMES`] (`head_angle`
//!   [rad], `fork_offset`, `front_wheel_radius`, `rear_wheel_radius`,
//!   `wheelbase` [m]): its value is the quantity's, applied with
//!   [`super::geometry::with_geometry`] so that the front frame moves with the
//!   steer axis; `trail` is derived and cannot be a variable;
//! - a frame move `<body>.<move>` with body `rear_wheel`, `rear_body`,
//!   `front_frame` or `front_wheel` and move `x_shift` or `z_shift` [m] (the
//!   mass centre moved from the base's by that much; the two frames only, the
//!   wheel centres are geometry), `mass_scale` (mass and inertia tensor
//!   multiplied by the factor, the body's density scaled) or `inertia_scale`
//!   (the inertia tensor only).
//!
//! A candidate x is built from the base in that order: parameters set, frames
//! moved and scaled (at the base geometry), geometry changed (which carries the
//! front frame). A parameter of a body may not be a variable together with a move
//! of that body, nor a geometric parameter (`w c lam rR rF`) together with a
//! geometric variable: each quantity has one variable.

use crate::error::{fmt_value, Error, Result};
use crate::models::WhippleModel;
use crate::params::{WhippleParameters, WHIPPLE_NAMES};

use super::geometry::{with_geometry, GeometryChange, GEOMETRY_NAMES};

/// The bodies a frame move acts on.
pub const BODIES: [&str; 4] = ["rear_wheel", "rear_body", "front_frame", "front_wheel"];
/// The frame moves.
pub const MOVES: [&str; 4] = ["x_shift", "z_shift", "mass_scale", "inertia_scale"];
/// The benchmark parameters that are geometry.
const GEOMETRIC_PARAMETERS: [&str; 5] = ["w", "c", "lam", "rR", "rF"];
/// Each body's benchmark parameters.
const BODY_PARAMETERS: [&[&str]; 4] = [
    &["mR", "IRxx", "IRyy"],
    &["xB", "zB", "mB", "IBxx", "IByy", "IBzz", "IBxz"],
    &["xH", "zH", "mH", "IHxx", "IHyy", "IHzz", "IHxz"],
    &["mF", "IFxx", "IFyy"],
];

/// What a variable sets.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variable {
    /// A benchmark parameter, by its index in [`WHIPPLE_NAMES`].
    Parameter(usize),
    /// A geometric quantity, by its index in [`GEOMETRY_NAMES`].
    Geometry(usize),
    /// A frame move: indices in [`BODIES`] and [`MOVES`].
    Move(usize, usize),
}

impl Variable {
    /// The variable of a name, or an error naming it.
    pub fn parse(name: &str) -> Result<Self> {
        if let Some(i) = WHIPPLE_NAMES.iter().position(|n| *n == name) {
            return Ok(Variable::Parameter(i));
        }
        if let Some(i) = GEOMETRY_NAMES.iter().position(|n| *n == name) {
            return Ok(Variable::Geometry(i));
        }
        if name == "trail" {
            return Err(Error::argument(
                "design variable",
                name,
                "is derived from the front wheel radius, the head angle and the fork \
                 offset: vary those",
            ));
        }
        if let Some((body, kind)) = name.split_once('.') {
            let b = BODIES.iter().position(|n| *n == body);
            let k = MOVES.iter().position(|n| *n == kind);
            if let (Some(b), Some(k)) = (b, k) {
                if k < 2 && (b == 0 || b == 3) {
                    return Err(Error::argument(
                        "design variable",
                        name,
                        "a wheel's centre is set by the geometry (wheel radius, wheel \
                         base), not shifted",
                    ));
                }
                return Ok(Variable::Move(b, k));
            }
        }
        Err(Error::argument(
            "design variable",
            name,
            &format!(
                "is unknown: expected a benchmark parameter ({}), a geometric quantity \
                 ({}) or <body>.<move> with body one of {} and move one of {}",
                WHIPPLE_NAMES.join(" "),
                GEOMETRY_NAMES.join(" "),
                BODIES.join(" "),
                MOVES.join(" ")
            ),
        ))
    }

    /// The body a parameter or a move belongs to, if any.
    fn body(&self) -> Option<usize> {
        match *self {
            Variable::Parameter(i) => BODY_PARAMETERS
                .iter()
                .position(|names| names.contains(&WHIPPLE_NAMES[i])),
            Variable::Move(b, _) => Some(b),
            Variable::Geometry(_) => None,
        }
    }

    fn is_geometric(&self) -> bool {
        match *self {
            Variable::Parameter(i) => GEOMETRIC_PARAMETERS.contains(&WHIPPLE_NAMES[i]),
            Variable::Geometry(_) => true,
            Variable::Move(..) => false,
        }
    }
}

/// A named variable with absolute bounds.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignVariable {
    /// Its name, as given.
    pub name: String,
    /// What it sets.
    pub variable: Variable,
    /// Lower bound (absolute, in the variable's unit).
    pub lower: f64,
    /// Upper bound, greater than the lower one.
    pub upper: f64,
}

impl DesignVariable {
    /// A variable, its name and bounds checked.
    pub fn new(name: &str, lower: f64, upper: f64) -> Result<Self> {
        let variable = Variable::parse(name)?;
        let bounds = format!("({}, {})", fmt_value(lower), fmt_value(upper));
        let label = format!("bounds of {name}");
        if !lower.is_finite() || !upper.is_finite() {
            return Err(Error::argument(&label, bounds, "must be finite"));
        }
        if lower >= upper {
            return Err(Error::argument(
                &label,
                bounds,
                "must have lower < upper (an empty or inverted interval)",
            ));
        }
        if matches!(variable, Variable::Move(_, k) if k >= 2) && lower < 0.0 {
            return Err(Error::argument(
                &label,
                bounds,
                "a scale factor's lower bound must be non-negative",
            ));
        }
        Ok(DesignVariable {
            name: name.to_string(),
            variable,
            lower,
            upper,
        })
    }
}

/// A base parameter set and the variables that change it.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignSpace {
    /// The base set (validated).
    pub base: WhippleParameters,
    /// The variables, in the order of a candidate's values.
    pub variables: Vec<DesignVariable>,
}

impl DesignSpace {
    /// A space, refusing duplicate names and two variables for one quantity.
    pub fn new(base: WhippleParameters, variables: Vec<DesignVariable>) -> Result<Self> {
        base.validate()?;
        if variables.is_empty() {
            return Err(Error::argument(
                "variables",
                "{}",
                "must name at least one design variable",
            ));
        }
        for (i, a) in variables.iter().enumerate() {
            for b in &variables[..i] {
                let clash = a.variable == b.variable
                    || (a.is_geometric_clash(b))
                    || (a.variable.body().is_some()
                        && a.variable.body() == b.variable.body()
                        && (matches!(a.variable, Variable::Move(..))
                            != matches!(b.variable, Variable::Move(..))));
                if clash {
                    return Err(Error::argument(
                        "design variable",
                        &a.name,
                        &format!(
                            "sets what '{}' sets: each quantity has one variable",
                            b.name
                        ),
                    ));
                }
            }
        }
        Ok(DesignSpace { base, variables })
    }

    /// The candidate of values `x` (one per variable, within its bounds),
    /// validated; an invalid one is an error naming the values.
    pub fn apply(&self, x: &[f64]) -> Result<WhippleParameters> {
        if x.len() != self.variables.len() {
            return Err(Error::argument(
                "x",
                format!("{} values", x.len()),
                &format!(
                    "must hold one value per variable ({})",
                    self.variables.len()
                ),
            ));
        }
        for (v, &value) in self.variables.iter().zip(x) {
            if !(value.is_finite() && value >= v.lower && value <= v.upper) {
                return Err(Error::argument(
                    &v.name,
                    fmt_value(value),
                    &format!(
                        "must be finite and within its bounds [{}, {}]",
                        fmt_value(v.lower),
                        fmt_value(v.upper)
                    ),
                ));
            }
        }
        self.build(x).map_err(|e| {
            let values = self
                .variables
                .iter()
                .zip(x)
                .map(|(v, value)| format!("{}={}", v.name, fmt_value(*value)))
                .collect::<Vec<_>>()
                .join(", ");
            Error::argument("candidate", values, &format!("is not a valid bicycle: {e}"))
        })
    }

    /// None for a feasible candidate (one [`Self::apply`] accepts), else the
    /// reason it is not.
    pub fn infeasibility(&self, x: &[f64]) -> Option<String> {
        self.apply(x).err().map(|e| e.to_string())
    }

    fn build(&self, x: &[f64]) -> Result<WhippleParameters> {
        let mut values = self.base.to_array();
        for (v, &value) in self.variables.iter().zip(x) {
            if let Variable::Parameter(i) = v.variable {
                if let Some(slot) = values.get_mut(i) {
                    *slot = value;
                }
            }
        }
        let mut p = WhippleParameters::from_array(values);
        for (v, &value) in self.variables.iter().zip(x) {
            if let Variable::Move(body, kind) = v.variable {
                move_body(&mut p, body, kind, value);
            }
        }
        let mut change = GeometryChange::default();
        for (v, &value) in self.variables.iter().zip(x) {
            if let Variable::Geometry(i) = v.variable {
                match i {
                    0 => change.head_angle = Some(value),
                    1 => change.fork_offset = Some(value),
                    2 => change.front_wheel_radius = Some(value),
                    3 => change.rear_wheel_radius = Some(value),
                    _ => change.wheelbase = Some(value),
                }
            }
        }
        p.validate()?;
        let candidate = with_geometry(&p, &change)?;
        // As every parameter set: the mass matrix must be positive definite.
        WhippleModel::new(candidate)?;
        Ok(candidate)
    }
}

impl DesignVariable {
    fn is_geometric_clash(&self, other: &DesignVariable) -> bool {
        self.variable.is_geometric()
            && other.variable.is_geometric()
            && (matches!(self.variable, Variable::Geometry(_))
                != matches!(other.variable, Variable::Geometry(_)))
    }
}

/// One frame move of body `body` (index in [`BODIES`]), kind `kind` (index in
/// [`MOVES`]).
pub fn move_body(p: &mut WhippleParameters, body: usize, kind: usize, value: f64) {
    let scale = |tensor: &mut [&mut f64]| tensor.iter_mut().for_each(|t| **t *= value);
    match (body, kind) {
        (1, 0) => p.x_b += value,
        (1, 1) => p.z_b += value,
        (2, 0) => p.x_h += value,
        (2, 1) => p.z_h += value,
        (0, k) => {
            if k == 2 {
                p.m_r *= value;
            }
            scale(&mut [&mut p.i_rxx, &mut p.i_ryy]);
        }
        (1, k) => {
            if k == 2 {
                p.m_b *= value;
            }
            scale(&mut [&mut p.i_bxx, &mut p.i_byy, &mut p.i_bzz, &mut p.i_bxz]);
        }
        (2, k) => {
            if k == 2 {
                p.m_h *= value;
            }
            scale(&mut [&mut p.i_hxx, &mut p.i_hyy, &mut p.i_hzz, &mut p.i_hxz]);
        }
        (_, k) => {
            if k == 2 {
                p.m_f *= value;
            }
            scale(&mut [&mut p.i_fxx, &mut p.i_fyy]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn space(vars: &[(&str, f64, f64)]) -> Result<DesignSpace> {
        let variables = vars
            .iter()
            .map(|(n, lo, hi)| DesignVariable::new(n, *lo, *hi))
            .collect::<Result<Vec<_>>>()?;
        DesignSpace::new(WhippleParameters::benchmark(), variables)
    }

    #[test]
    fn names_and_bounds_are_checked() {
        for (vars, word) in [
            (vec![("nope", 0.0, 1.0)], "nope"),
            (vec![("trail", 0.0, 1.0)], "derived"),
            (
                vec![("front_wheel.x_shift", 0.0, 1.0)],
                "front_wheel.x_shift",
            ),
            (vec![("w", 1.0, 1.0)], "bounds of w"),
            (vec![("w", 2.0, 1.0)], "inverted"),
            (vec![("w", 1.0, f64::INFINITY)], "finite"),
            (vec![("rear_body.mass_scale", -1.0, 1.0)], "non-negative"),
            (vec![("w", 1.0, 2.0), ("wheelbase", 1.0, 2.0)], "wheelbase"),
            (
                vec![("mB", 1.0, 2.0), ("rear_body.mass_scale", 1.0, 2.0)],
                "rear_body",
            ),
            (vec![("mB", 1.0, 2.0), ("mB", 1.0, 2.0)], "mB"),
        ] {
            let e = space(&vars).unwrap_err().to_string();
            assert!(e.contains(word), "{e}");
        }
    }

    #[test]
    fn a_candidate_is_validated_and_named() {
        let s = space(&[
            ("head_angle", 1.0, 1.5),
            ("front_frame.mass_scale", 0.0, 2.0),
        ])
        .unwrap();
        let p = s.apply(&[72f64.to_radians(), 1.0]).unwrap();
        let b = WhippleParameters::benchmark();
        for (a, e) in p.to_array().iter().zip(b.to_array()) {
            assert!((a - e).abs() < 1e-14);
        }
        let p = s.apply(&[1.2, 2.0]).unwrap();
        assert_eq!(p.m_h, 8.0);
        let e = s.apply(&[1.6, 1.0]).unwrap_err().to_string();
        assert!(e.contains("head_angle"), "{e}");
        let s = space(&[("rear_body.x_shift", -1.0, 1.0), ("mB", 0.0, 100.0)]);
        assert!(s.is_err());
        // All masses zero: a constraint violation naming the values.
        let s = space(&[
            ("mB", 0.0, 100.0),
            ("mR", 0.0, 3.0),
            ("mF", 0.0, 3.0),
            ("mH", 0.0, 5.0),
        ])
        .unwrap();
        let e = s.infeasibility(&[0.0, 0.0, 0.0, 0.0]).unwrap();
        assert!(e.contains("mB=0") && e.contains("total mass"), "{e}");
    }
}
