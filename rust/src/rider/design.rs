//! The rider's LQ preview design at one speed (Tomizuka 1975; Sharp 2007).
//!
//! The internal model augmented with the path errors (and, by default, the
//! rider's own neuromuscular low pass; see [`crate::closed_loop::augment`]),
//! x' = A x + B u + E κ, is discretised exactly at the sample time Ts. Q and R
//! are Bryson weights, Q_ii = 1/s_i² for the state scale s_i (the deviation that
//! costs as much as a torque of `torque_scale`), R = I/torque_scale² (by default
//! the torque scale follows the bicycle: [`bicycle_torque_scale`]); the
//! feedback and preview gains come from the DARE (see [`crate::riccati`]):
//! u_k = −K x_k − Σ_j K_j κ_{k+j}.

use nalgebra::DMatrix;

use super::properties::{RiderProperties, DEFAULT_STATE_SCALES, DEFAULT_TORQUE_SCALE};
use crate::closed_loop::augment::{augment, input_column, Augmentation, Neuromuscular};
use crate::error::{Error, Result};
use crate::models::{LinearModel, WhippleModel};
use crate::numerics::discretise;
use crate::params::WhippleParameters;
use crate::riccati::{preview_gains, PreviewGains};

/// The Bryson torque scale of a rider who does not set one [N m]:
/// [`DEFAULT_TORQUE_SCALE`] (sized for the benchmark bicycle with its rider)
/// times the ratio of the gravitational roll stiffness g K0[roll, roll] (the
/// weight moment m h of bicycle and rider per radian) of the internal model's
/// Whipple reduction to the benchmark's. A light bare bicycle then gets steer
/// gains in proportion to its weight: with the benchmark's 2 N m, a 10–35 kg
/// frame on slipping tyres is steered so hard that the tyre lag its rider's
/// Whipple model lacks drives a 3.5–4 Hz limit cycle at the torque limit
/// (docs/models.rst).
pub fn bicycle_torque_scale(internal: &dyn LinearModel) -> Result<f64> {
    let roll_stiffness = |p: WhippleParameters| -> Result<f64> {
        Ok(p.g * WhippleModel::new(p)?.canonical().k0[(0, 0)])
    };
    let ratio = roll_stiffness(internal.whipple_reduction())?
        / roll_stiffness(WhippleParameters::benchmark())?;
    if !(ratio.is_finite() && ratio > 0.0) {
        return Err(Error::argument(
            "internal model",
            internal.name(),
            &format!(
                "has a gravitational roll stiffness of {ratio:e} times the benchmark's: \
                 set torque_scale for it"
            ),
        ));
    }
    Ok(DEFAULT_TORQUE_SCALE * ratio)
}

/// The rider's controller at one speed.
#[derive(Debug, Clone, PartialEq)]
pub struct RiderDesign {
    /// Speed of the design [m/s].
    pub speed: f64,
    /// Internal state names: `lateral_deviation`, `heading_error`, the internal
    /// model's states, then (with a neuromuscular model) `applied_<input>` and
    /// `applied_<input>_rate` per channel.
    pub state_names: Vec<String>,
    /// Number of sensed internal states (path errors and internal-model states);
    /// the remaining states are the neuromuscular ones.
    pub n_sensed: usize,
    /// Internal-model indices of the rider's input channels.
    pub input_columns: Vec<usize>,
    /// Continuous augmented model x' = A x + B u + E κ.
    pub a: DMatrix<f64>,
    /// Continuous input matrix, one column per rider input.
    pub b: DMatrix<f64>,
    /// Continuous curvature input (one column).
    pub e: DMatrix<f64>,
    /// Discrete model at Ts.
    pub a_d: DMatrix<f64>,
    /// Discrete input matrix.
    pub b_d: DMatrix<f64>,
    /// Discrete curvature input.
    pub e_d: DMatrix<f64>,
    /// State weight Q (diagonal).
    pub q: DMatrix<f64>,
    /// Input weight R (diagonal).
    pub r: DMatrix<f64>,
    /// Sample time Ts of the discrete model [s].
    pub sample_time: f64,
    /// DARE solution, feedback gain K and preview gains K_j.
    pub gains: PreviewGains,
}

/// Designs the rider's controller on `internal` at `speed`.
pub fn design(
    internal: &dyn LinearModel,
    properties: &RiderProperties,
    speed: f64,
) -> Result<RiderDesign> {
    properties.validate()?;
    if !(speed.is_finite() && speed > 0.0) {
        return Err(Error::InvalidSpeed {
            value: speed,
            reason: "must be positive for the rider's path-error model".into(),
        });
    }
    let input_columns = properties
        .inputs
        .iter()
        .map(|name| input_column(internal, name, "inputs", "internal"))
        .collect::<Result<Vec<_>>>()?;
    let neuromuscular = properties.neuromuscular_model.then_some(Neuromuscular {
        frequency: properties.neuromuscular_frequency,
        damping: properties.neuromuscular_damping,
    });
    let system = augment(
        internal,
        speed,
        &input_columns,
        &[],
        &properties.inputs,
        &Augmentation {
            path_errors: true,
            neuromuscular,
            heading: false,
            lateral_position: false,
        },
    )?;
    let n = system.n_states();
    let m = input_columns.len();
    let n_sensed = internal.n_states() + 2;
    for name in properties.state_scales.keys() {
        let known = system.state_names.iter().any(|s| s == name)
            || DEFAULT_STATE_SCALES.iter().any(|(s, _)| s == name);
        if !known {
            return Err(Error::argument(
                "state_scales",
                format!("'{name}'"),
                &format!(
                    "is not a state of the internal {} model (states: {})",
                    internal.name(),
                    system.state_names.join(", ")
                ),
            ));
        }
    }

    let mut be = DMatrix::zeros(n, m + 1);
    be.view_mut((0, 0), (n, m)).copy_from(&system.b);
    be.set_column(m, &system.e);
    let (a_d, be_d) = discretise(&system.a, &be, properties.sample_time);
    let b_d = be_d.view((0, 0), (n, m)).into_owned();
    let e_d = be_d.view((0, m), (n, 1)).into_owned();

    let weight = |scale: f64| {
        if scale.is_infinite() {
            0.0
        } else {
            1.0 / (scale * scale)
        }
    };
    let mut q = DMatrix::zeros(n, n);
    q[(0, 0)] = weight(properties.lateral_deviation_scale);
    q[(1, 1)] = weight(properties.heading_error_scale);
    for (j, name) in system.state_names.iter().enumerate().skip(2) {
        if let Some(&scale) = properties.state_scales.get(name) {
            q[(j, j)] = weight(scale);
        }
    }
    let torque_scale = match properties.torque_scale {
        Some(scale) => scale,
        None => bicycle_torque_scale(internal)?,
    };
    let r = DMatrix::identity(m, m) * weight(torque_scale);
    let gains = preview_gains(&a_d, &b_d, &e_d, &q, &r, properties.preview_samples())?;
    Ok(RiderDesign {
        speed,
        state_names: system.state_names,
        n_sensed,
        input_columns,
        e: DMatrix::from_column_slice(n, 1, system.e.as_slice()),
        a: system.a,
        b: system.b,
        a_d,
        b_d,
        e_d,
        q,
        r,
        sample_time: properties.sample_time,
        gains,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::WhippleModel;

    #[test]
    fn default_design_stabilises_the_internal_model() {
        let model = WhippleModel::benchmark();
        for speed in [2.0, 4.0, 6.0, 8.0] {
            let d = design(&model, &RiderProperties::default(), speed).expect("design");
            let a_cl = &d.a_d - &d.b_d * &d.gains.feedback;
            let radius = a_cl
                .complex_eigenvalues()
                .iter()
                .map(|z| z.norm())
                .fold(0.0, f64::max);
            assert!(radius < 1.0, "{speed}: spectral radius {radius}");
            assert_eq!(d.gains.preview.len(), 200);
            assert_eq!(d.state_names[0], "lateral_deviation");
        }
    }

    #[test]
    fn bad_properties_are_rejected() {
        let model = WhippleModel::benchmark();
        let mut scales = RiderProperties::default().state_scales;
        scales.insert("rol".into(), 0.1);
        let bad = [
            RiderProperties {
                perception_delay: -0.1,
                ..Default::default()
            },
            RiderProperties {
                perception_delay: 0.105,
                ..Default::default()
            },
            RiderProperties {
                sample_time: 0.0,
                ..Default::default()
            },
            RiderProperties {
                inputs: vec!["lean_torque".into()],
                ..Default::default()
            },
            RiderProperties {
                state_scales: scales,
                ..Default::default()
            },
        ];
        for p in bad {
            let err = design(&model, &p, 4.0).expect_err("bad");
            assert!(matches!(err, Error::InvalidArgument { .. }), "{err}");
        }
        assert!(design(&model, &RiderProperties::default(), 0.0).is_err());
    }
}
