//! The geometry of a Whipple bicycle in a designer's terms (head angle, fork
//! offset, wheel radii, wheel base; trail derived) and the rule by which a change
//! of geometry moves the bodies of a benchmark parameter set (Meijaard et al.
//! 2007; axes x forward, z down, origin at the rear contact).
//!
//! The front wheel centre is at (w, -rF). The steer axis, tilted back by
//! `lam` from the vertical, runs a perpendicular distance `d` (the fork offset,
//! positive when the wheel centre is ahead of the axis) behind the wheel
//! centre, and meets the ground a trail c = (rF sin lam - d) / cos lam ahead of
//! the front contact.
//!
//! What moves with what:
//! - the front frame (fork and handlebar: `xH`, `zH`, `IH..`) is one rigid body
//!   with the steer axis. Its pose in the frame of the steer axis (origin at
//!   the foot of the perpendicular from the wheel centre, axes along and across
//!   the axis) is kept; the axis is placed by the new geometry. A head angle
//!   change therefore turns the front frame about the front wheel centre, its
//!   inertia tensor rotated (R I R^T), its mass unchanged; a fork offset change
//!   moves it across the axis; a front wheel radius change lifts it with the
//!   wheel centre; a wheel base change moves it forward with the front wheel.
//! - the front wheel keeps its mass and inertia (symmetric about its axle, so a
//!   rotation in the plane of symmetry leaves its tensor unchanged) and stays on
//!   the ground: its centre is at height rF above the front contact.
//! - the rear wheel's radius moves only the rear wheel centre; the rear body
//!   (rear frame and rider, `xB`, `zB`, `IB..`) is not moved by any geometric
//!   change: move it with its own frame moves.
//!
//! The result depends only on the final geometry, not on the order of the
//! changes.

use crate::error::{Error, Result};
use crate::params::WhippleParameters;

/// The geometry of a Whipple bicycle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Geometry {
    /// Head angle from the horizontal, pi/2 - lam [rad].
    pub head_angle: f64,
    /// Fork offset: perpendicular distance of the front wheel centre from the
    /// steer axis, positive forward [m].
    pub fork_offset: f64,
    /// Trail, derived: (rF sin lam - d) / cos lam [m].
    pub trail: f64,
    /// Front wheel radius [m].
    pub front_wheel_radius: f64,
    /// Rear wheel radius [m].
    pub rear_wheel_radius: f64,
    /// Wheel base [m].
    pub wheelbase: f64,
}

/// A change of geometry: each field that is `Some` is set, the others kept.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct GeometryChange {
    /// New head angle [rad], within (0, pi).
    pub head_angle: Option<f64>,
    /// New fork offset [m].
    pub fork_offset: Option<f64>,
    /// New front wheel radius [m].
    pub front_wheel_radius: Option<f64>,
    /// New rear wheel radius [m].
    pub rear_wheel_radius: Option<f64>,
    /// New wheel base [m].
    pub wheelbase: Option<f64>,
}

/// The names of the geometric quantities that can be set, in the order of
/// [`GeometryChange`]; `trail` is derived and cannot be set.
pub const GEOMETRY_NAMES: [&str; 5] = [
    "head_angle",
    "fork_offset",
    "front_wheel_radius",
    "rear_wheel_radius",
    "wheelbase",
];

/// Trail from the front wheel radius, the steer axis tilt and the fork offset.
pub fn trail(front_wheel_radius: f64, lam: f64, fork_offset: f64) -> f64 {
    (front_wheel_radius * lam.sin() - fork_offset) / lam.cos()
}

/// Fork offset from the front wheel radius, the steer axis tilt and the trail
/// (the inverse of [`trail`]).
pub fn fork_offset(front_wheel_radius: f64, lam: f64, trail: f64) -> f64 {
    front_wheel_radius * lam.sin() - trail * lam.cos()
}

/// The geometry of a parameter set.
pub fn geometry(p: &WhippleParameters) -> Geometry {
    Geometry {
        head_angle: std::f64::consts::FRAC_PI_2 - p.lam,
        fork_offset: fork_offset(p.r_f, p.lam, p.c),
        trail: p.c,
        front_wheel_radius: p.r_f,
        rear_wheel_radius: p.r_r,
        wheelbase: p.w,
    }
}

/// Rotation by `angle` about the y axis applied to the vector (x, z): positive
/// turns z towards x, which takes a steer axis of tilt lam to lam + angle.
fn rotate(angle: f64, x: f64, z: f64) -> (f64, f64) {
    let (s, c) = angle.sin_cos();
    (c * x + s * z, -s * x + c * z)
}

/// R I R^T for the xz block (ixx, izz, ixz) of a tensor and the rotation of
/// [`rotate`].
fn rotate_inertia(angle: f64, ixx: f64, izz: f64, ixz: f64) -> (f64, f64, f64) {
    let (s, c) = angle.sin_cos();
    let xx = c * c * ixx + 2.0 * c * s * ixz + s * s * izz;
    let zz = s * s * ixx - 2.0 * c * s * ixz + c * c * izz;
    let xz = -c * s * ixx + (c * c - s * s) * ixz + c * s * izz;
    (xx, zz, xz)
}

/// The foot of the perpendicular from the front wheel centre on the steer axis.
fn steer_axis_foot(g: &Geometry, lam: f64) -> (f64, f64) {
    // Unit normal to the axis, pointing forward: (cos lam, -sin lam).
    (
        g.wheelbase - g.fork_offset * lam.cos(),
        -g.front_wheel_radius + g.fork_offset * lam.sin(),
    )
}

fn check(name: &str, value: f64, ok: bool, reason: &str) -> Result<()> {
    if value.is_finite() && ok {
        Ok(())
    } else {
        Err(Error::argument(
            name,
            crate::error::fmt_value(value),
            reason,
        ))
    }
}

/// `p` with the geometry changed as `change` says, the front frame carried
/// with the steer axis (see the module documentation), and the result
/// validated like any parameter set.
pub fn with_geometry(p: &WhippleParameters, change: &GeometryChange) -> Result<WhippleParameters> {
    let old = geometry(p);
    let mut new = old;
    if let Some(value) = change.head_angle {
        let pi = std::f64::consts::PI;
        check(
            "head_angle",
            value,
            value > 0.0 && value < pi,
            "must lie within (0, pi) rad",
        )?;
        new.head_angle = value;
    }
    if let Some(value) = change.fork_offset {
        check("fork_offset", value, true, "must be finite")?;
        new.fork_offset = value;
    }
    if let Some(value) = change.front_wheel_radius {
        check("front_wheel_radius", value, value > 0.0, "must be positive")?;
        new.front_wheel_radius = value;
    }
    if let Some(value) = change.rear_wheel_radius {
        check("rear_wheel_radius", value, value > 0.0, "must be positive")?;
        new.rear_wheel_radius = value;
    }
    if let Some(value) = change.wheelbase {
        check("wheelbase", value, value > 0.0, "must be positive")?;
        new.wheelbase = value;
    }
    let mut q = *p;
    if new == old {
        return Ok(q);
    }
    let lam_old = p.lam;
    let lam_new = if new.head_angle == old.head_angle {
        lam_old
    } else {
        std::f64::consts::FRAC_PI_2 - new.head_angle
    };
    q.lam = lam_new;
    q.w = new.wheelbase;
    q.r_f = new.front_wheel_radius;
    q.r_r = new.rear_wheel_radius;
    if lam_new != lam_old
        || new.fork_offset != old.fork_offset
        || new.front_wheel_radius != old.front_wheel_radius
    {
        q.c = trail(new.front_wheel_radius, lam_new, new.fork_offset);
    }
    // The front frame: its mass centre relative to the old foot of the axis,
    // turned by the change of tilt, placed at the new foot; a pure translation
    // adds the move of the foot so that an unmoved coordinate stays to the bit.
    let (fx, fz) = steer_axis_foot(&old, lam_old);
    let (gx, gz) = steer_axis_foot(&new, lam_new);
    let turn = lam_new - lam_old;
    if turn == 0.0 {
        q.x_h = p.x_h + (gx - fx);
        q.z_h = p.z_h + (gz - fz);
    } else {
        let (dx, dz) = rotate(turn, p.x_h - fx, p.z_h - fz);
        q.x_h = gx + dx;
        q.z_h = gz + dz;
        let (xx, zz, xz) = rotate_inertia(turn, p.i_hxx, p.i_hzz, p.i_hxz);
        q.i_hxx = xx;
        q.i_hzz = zz;
        q.i_hxz = xz;
    }
    q.validate()?;
    Ok(q)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64, tol: f64) {
        assert!((a - b).abs() <= tol, "{a} != {b}");
    }

    #[test]
    fn benchmark_geometry_is_the_published_one() {
        let g = geometry(&WhippleParameters::benchmark());
        close(g.head_angle.to_degrees(), 72.0, 1e-12);
        close(g.trail, 0.08, 0.0);
        // rF sin(18 deg) - c cos(18 deg), computed by hand: 0.0320714...
        close(
            g.fork_offset,
            0.35 * 0.309_016_994_374_947_4 - 0.08 * 0.951_056_516_295_153_6,
            1e-15,
        );
    }

    #[test]
    fn a_head_angle_change_round_trips_and_keeps_the_front_frame() {
        let p = WhippleParameters::benchmark();
        let target = 68f64.to_radians();
        let change = GeometryChange {
            head_angle: Some(target),
            ..Default::default()
        };
        let q = with_geometry(&p, &change).unwrap();
        let g = geometry(&q);
        close(g.head_angle, target, 1e-12);
        close(g.fork_offset, geometry(&p).fork_offset, 1e-12);
        close(q.i_hxx + q.i_hzz, p.i_hxx + p.i_hzz, 1e-15);
        close(
            q.i_hxx * q.i_hzz - q.i_hxz * q.i_hxz,
            p.i_hxx * p.i_hzz - p.i_hxz * p.i_hxz,
            1e-15,
        );
        // Distance of the front frame's mass centre from the wheel centre kept.
        let r = |x: f64, z: f64, w: f64, rf: f64| ((x - w).powi(2) + (z + rf).powi(2)).sqrt();
        close(
            r(q.x_h, q.z_h, q.w, q.r_f),
            r(p.x_h, p.z_h, p.w, p.r_f),
            1e-14,
        );
        // A slacker head angle gives more trail (same fork offset).
        assert!(q.c > p.c);
        // Back to 72 degrees returns the set.
        let back = with_geometry(
            &q,
            &GeometryChange {
                head_angle: Some(72f64.to_radians()),
                ..Default::default()
            },
        )
        .unwrap();
        for (a, b) in back.to_array().iter().zip(p.to_array()) {
            close(*a, b, 1e-13);
        }
    }

    #[test]
    fn bad_values_are_named() {
        let p = WhippleParameters::benchmark();
        let e = with_geometry(
            &p,
            &GeometryChange {
                head_angle: Some(f64::NAN),
                ..Default::default()
            },
        )
        .unwrap_err();
        assert!(e.to_string().contains("head_angle"), "{e}");
        let e = with_geometry(
            &p,
            &GeometryChange {
                wheelbase: Some(-1.0),
                ..Default::default()
            },
        )
        .unwrap_err();
        assert!(e.to_string().contains("wheelbase"), "{e}");
    }
}
