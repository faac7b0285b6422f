//! The augmented linear system shared by the rider's design, the closed loop
//! and the transfer functions: a model x_m' = A x_m + B u with, as asked for,
//!
//! * the path errors in front, linearised about the path (e_y > 0 right of
//!   the path, κ > 0 for a right-hand curve):
//!   e_y' = v e_ψ + u(x_m),  e_ψ' = r(x_m) − v κ;
//! * a neuromuscular low pass per commanded channel behind the model,
//!   T'' = ω² (u_c − T) − 2 ζ ω T', whose output T drives the model's input;
//! * the heading ψ' = r(x_m) and the lateral position y' = v ψ + u(x_m) last.
//!
//! u and r are the model's lateral-velocity and yaw-rate rows (ground-plane
//! kinematics, linearised about straight running). The state order is
//! [e_y, e_ψ | x_m | T_1, T_1', … | ψ | y], each block present only when asked for.

use nalgebra::{DMatrix, DVector};

use crate::error::{Error, Result};
use crate::models::LinearModel;

/// Names of the two path-error states that lead the augmented state.
pub const PATH_ERROR_STATES: [&str; 2] = ["lateral_deviation", "heading_error"];

/// A second-order low pass from commanded to applied torque.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Neuromuscular {
    /// Natural frequency ω [rad/s].
    pub frequency: f64,
    /// Damping ratio ζ [-].
    pub damping: f64,
}

/// Which blocks to add around the model.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Augmentation {
    /// Lateral deviation and heading error in front, with a curvature input.
    pub path_errors: bool,
    /// A neuromuscular low pass on every commanded channel.
    pub neuromuscular: Option<Neuromuscular>,
    /// The heading ψ behind the model.
    pub heading: bool,
    /// The lateral position y behind the heading (needs `heading`).
    pub lateral_position: bool,
}

/// z' = A z + B c + D w + E κ, with c the commanded channels, w the inputs that
/// drive the model directly and κ the path curvature.
#[derive(Debug, Clone, PartialEq)]
pub struct AugmentedSystem {
    /// System matrix.
    pub a: DMatrix<f64>,
    /// Commanded channels, one column each (through the low pass when there is one).
    pub b: DMatrix<f64>,
    /// Direct model inputs, one column each.
    pub d: DMatrix<f64>,
    /// Curvature input (zero without path errors).
    pub e: DVector<f64>,
    /// State names: path errors, the model's states, `applied_<channel>` and
    /// `applied_<channel>_rate`, `heading`, `lateral_position`.
    pub state_names: Vec<String>,
    /// Index of the model's first state.
    pub model_offset: usize,
    /// Index of the first neuromuscular state, when there is a low pass.
    pub neuromuscular_offset: Option<usize>,
    /// Index of the heading, when there is one.
    pub heading_index: Option<usize>,
    /// Index of the lateral position, when there is one.
    pub lateral_index: Option<usize>,
}

impl AugmentedSystem {
    /// Number of states.
    pub fn n_states(&self) -> usize {
        self.a.nrows()
    }
}

/// The model input column named `name`, or an error listing the inputs; `what`
/// names the argument in the message and `role` the model ("internal",
/// "plant").
pub fn input_column(model: &dyn LinearModel, name: &str, what: &str, role: &str) -> Result<usize> {
    model.input_index(name).ok_or_else(|| {
        Error::argument(
            what,
            format!("'{name}'"),
            &format!(
                "is not an input of the {role} {} model (inputs: {})",
                model.name(),
                model.input_names().join(", ")
            ),
        )
    })
}

/// Builds the augmented system of `model` at `speed` with the commanded channels
/// on the model inputs `commanded` and the direct inputs `direct` (column indices).
pub fn augment(
    model: &dyn LinearModel,
    speed: f64,
    commanded: &[usize],
    direct: &[usize],
    channel_names: &[String],
    augmentation: &Augmentation,
) -> Result<AugmentedSystem> {
    if augmentation.lateral_position && !augmentation.heading {
        return Err(Error::argument(
            "augmentation",
            "lateral position without heading",
            "the lateral position integrates the heading",
        ));
    }
    let ss = model.state_space(speed)?;
    let n_m = model.n_states();
    let needs_rows = augmentation.path_errors || augmentation.heading;
    let (yaw, lateral) = if needs_rows {
        (model.yaw_rate_row(speed)?, model.lateral_velocity_row())
    } else {
        (DVector::zeros(n_m), DVector::zeros(n_m))
    };
    let m = commanded.len();
    let offset = if augmentation.path_errors { 2 } else { 0 };
    let nm_offset = offset + n_m;
    let n_nm = if augmentation.neuromuscular.is_some() {
        2 * m
    } else {
        0
    };
    let heading_index = augmentation.heading.then_some(nm_offset + n_nm);
    let lateral_index = augmentation
        .lateral_position
        .then_some(nm_offset + n_nm + 1);
    let n = nm_offset
        + n_nm
        + usize::from(augmentation.heading)
        + usize::from(augmentation.lateral_position);

    let mut a = DMatrix::zeros(n, n);
    let mut b = DMatrix::zeros(n, m);
    let mut d = DMatrix::zeros(n, direct.len());
    let mut e = DVector::zeros(n);
    a.view_mut((offset, offset), (n_m, n_m)).copy_from(&ss.a);
    let mut names: Vec<String> = Vec::with_capacity(n);
    if augmentation.path_errors {
        names.extend(PATH_ERROR_STATES.iter().map(|s| s.to_string()));
        a[(0, 1)] = speed;
        for j in 0..n_m {
            a[(0, offset + j)] = lateral[j];
            a[(1, offset + j)] = yaw[j];
        }
        e[1] = -speed;
    }
    names.extend(model.state_names().iter().map(|s| s.to_string()));
    for (k, &column) in commanded.iter().enumerate() {
        match augmentation.neuromuscular {
            Some(low_pass) => {
                let t = nm_offset + 2 * k;
                let omega = low_pass.frequency;
                for i in 0..n_m {
                    a[(offset + i, t)] = ss.b[(i, column)];
                }
                a[(t, t + 1)] = 1.0;
                a[(t + 1, t)] = -omega * omega;
                a[(t + 1, t + 1)] = -2.0 * low_pass.damping * omega;
                b[(t + 1, k)] = omega * omega;
            }
            None => {
                for i in 0..n_m {
                    b[(offset + i, k)] = ss.b[(i, column)];
                }
            }
        }
    }
    if augmentation.neuromuscular.is_some() {
        for channel in channel_names.iter().take(m) {
            names.push(format!("applied_{channel}"));
            names.push(format!("applied_{channel}_rate"));
        }
    }
    for (k, &column) in direct.iter().enumerate() {
        for i in 0..n_m {
            d[(offset + i, k)] = ss.b[(i, column)];
        }
    }
    if let Some(psi) = heading_index {
        names.push("heading".into());
        for j in 0..n_m {
            a[(psi, offset + j)] = yaw[j];
        }
    }
    if let Some(y) = lateral_index {
        names.push("lateral_position".into());
        for j in 0..n_m {
            a[(y, offset + j)] = lateral[j];
        }
        a[(y, nm_offset + n_nm)] = speed;
    }
    Ok(AugmentedSystem {
        a,
        b,
        d,
        e,
        state_names: names,
        model_offset: offset,
        neuromuscular_offset: augmentation.neuromuscular.map(|_| nm_offset),
        heading_index,
        lateral_index,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::WhippleModel;

    #[test]
    fn blocks_land_where_the_layout_says() {
        let model = WhippleModel::benchmark();
        let v = 4.0;
        let steer = model.input_index("steer_torque").expect("steer");
        let roll = model.input_index("roll_torque").expect("roll");
        let aug = augment(
            &model,
            v,
            &[steer],
            &[roll],
            &["steer_torque".into()],
            &Augmentation {
                path_errors: true,
                neuromuscular: Some(Neuromuscular {
                    frequency: 30.0,
                    damping: 0.7,
                }),
                heading: true,
                lateral_position: true,
            },
        )
        .expect("augment");
        assert_eq!(aug.n_states(), 2 + 4 + 2 + 2);
        assert_eq!(aug.state_names[6], "applied_steer_torque");
        assert_eq!(aug.heading_index, Some(8));
        let ss = model.state_space(v).expect("ss");
        let yaw = model.yaw_rate_row(v).expect("yaw");
        // e_ψ' and ψ' share the yaw-rate row; e_y' = v e_ψ; y' = v ψ.
        for j in 0..4 {
            assert_eq!(aug.a[(1, 2 + j)], yaw[j]);
            assert_eq!(aug.a[(8, 2 + j)], yaw[j]);
        }
        assert_eq!(aug.a[(0, 1)], v);
        assert_eq!(aug.a[(9, 8)], v);
        assert_eq!(aug.e[1], -v);
        // The applied torque drives the model like its input column.
        for i in 0..4 {
            assert_eq!(aug.a[(2 + i, 6)], ss.b[(i, steer)]);
            assert_eq!(aug.d[(2 + i, 0)], ss.b[(i, roll)]);
        }
        assert_eq!(aug.b[(7, 0)], 900.0);
        assert_eq!(aug.a[(7, 6)], -900.0);
        assert!((aug.a[(7, 7)] + 42.0).abs() < 1e-12);
    }

    #[test]
    fn without_a_low_pass_the_command_drives_the_model() {
        let model = WhippleModel::benchmark();
        let steer = model.input_index("steer_torque").expect("steer");
        let aug = augment(
            &model,
            3.0,
            &[steer],
            &[],
            &["steer_torque".into()],
            &Augmentation::default(),
        )
        .expect("augment");
        let ss = model.state_space(3.0).expect("ss");
        assert_eq!(aug.a, ss.a);
        assert_eq!(aug.b.column(0), ss.b.column(steer));
    }

    // Tests added for the cargo-mutants run (issue 12).

    #[test]
    fn two_channels_each_get_their_own_low_pass() {
        // Roll and steer torque commanded through a second-order low pass each:
        // two states per channel, [applied, rate], then heading and position.
        let model = WhippleModel::benchmark();
        let v = 5.0;
        let (roll, steer) = (
            model.input_index("roll_torque").expect("roll"),
            model.input_index("steer_torque").expect("steer"),
        );
        let (omega, zeta) = (20.0, 0.5);
        let aug = augment(
            &model,
            v,
            &[roll, steer],
            &[],
            &["roll_torque".into(), "steer_torque".into()],
            &Augmentation {
                path_errors: true,
                neuromuscular: Some(Neuromuscular {
                    frequency: omega,
                    damping: zeta,
                }),
                heading: true,
                lateral_position: true,
            },
        )
        .expect("augment");
        assert_eq!(aug.n_states(), 2 + 4 + 2 * 2 + 2);
        assert_eq!(aug.state_names.len(), aug.n_states());
        assert_eq!(aug.neuromuscular_offset, Some(6));
        assert_eq!((aug.heading_index, aug.lateral_index), (Some(10), Some(11)));
        assert_eq!(aug.state_names[8], "applied_steer_torque");
        assert_eq!(aug.state_names[9], "applied_steer_torque_rate");
        let ss = model.state_space(v).expect("ss");
        for (k, column) in [roll, steer].into_iter().enumerate() {
            let t = 6 + 2 * k;
            assert_eq!(aug.a[(t, t + 1)], 1.0);
            assert_eq!(aug.a[(t + 1, t)], -omega * omega);
            assert_eq!(aug.a[(t + 1, t + 1)], -2.0 * zeta * omega);
            assert_eq!(aug.b[(t + 1, k)], omega * omega);
            for i in 0..4 {
                assert_eq!(aug.a[(2 + i, t)], ss.b[(i, column)]);
            }
        }
        assert_eq!(aug.a[(11, 10)], v);
    }

    #[test]
    fn a_slipping_model_adds_its_lateral_velocity_to_both_lateral_rates() {
        // With laterally slipping tyres the rear contact point has a lateral
        // velocity of its own: e_y' = v e_psi + v_lat and y' = v psi + v_lat.
        let model = crate::models::DetailedModel::benchmark_with_rider();
        let v = 5.0;
        let steer = model.input_index("steer_torque").expect("steer");
        let n_m = model.n_states();
        let slip = model.state_index("lateral_velocity").expect("slip");
        let aug = augment(
            &model,
            v,
            &[steer],
            &[],
            &["steer_torque".into()],
            &Augmentation {
                path_errors: true,
                neuromuscular: None,
                heading: true,
                lateral_position: true,
            },
        )
        .expect("augment");
        let (psi, y) = (2 + n_m, 2 + n_m + 1);
        assert_eq!((aug.heading_index, aug.lateral_index), (Some(psi), Some(y)));
        for j in 0..n_m {
            let expected = if j == slip { 1.0 } else { 0.0 };
            assert_eq!(aug.a[(0, 2 + j)], expected, "e_y' on state {j}");
            assert_eq!(aug.a[(y, 2 + j)], expected, "y' on state {j}");
        }
        assert_eq!(aug.a[(0, 1)], v);
        assert_eq!(aug.a[(y, psi)], v);
    }
}
