//! The crossover rider's whole closed loop and its loops as state spaces.
//!
//! The whole loop (every loop closed): z' = A_cl z + B_cl [y_c, f], outputs
//! every state, y_Q and the rider's command U_nm, with
//! A_cl = A − b Σ_l P_l C_l, the y_c column b P_Y and f the model's lateral
//! force (if it has one). y_c is the commanded lateral position of the front
//! contact as the outer loop sees it (the path previewed and filtered: the
//! simulation adds that in front).
//!
//! Each loop j, for Bode plots: its open loop L_j = P_j C_j (sI − A_{j−1})⁻¹ b
//! (the inner loops closed, its own feedback open, its gain in) and its closed
//! loop s_j / c_j = P_j C_j (sI − A_j)⁻¹ b.

use nalgebra::{DMatrix, DVector};

use super::loops::{LoopPlant, LOOP_NAMES, OUTPUT_NAMES};
use super::properties::CrossoverGains;

/// A continuous linear system x' = A x + B u, y = C x + D u with names.
#[derive(Debug, Clone, PartialEq)]
pub struct ClosedLoopSystem {
    /// System matrix.
    pub a: DMatrix<f64>,
    /// Input matrix.
    pub b: DMatrix<f64>,
    /// Output matrix.
    pub c: DMatrix<f64>,
    /// Feed-through matrix.
    pub d: DMatrix<f64>,
    /// State names.
    pub state_names: Vec<String>,
    /// Input names: `commanded_lateral_position`, then the model's lateral force.
    pub input_names: Vec<String>,
    /// Output names: the states, `front_lateral_position`, `rider_command`.
    pub output_names: Vec<String>,
}

/// One loop's open and closed loop, single input single output.
#[derive(Debug, Clone, PartialEq)]
pub struct LoopSystem {
    /// The loop's name (`delta`, `roll_rate`, `roll`, `heading`, `lateral`).
    pub name: &'static str,
    /// The fed-back output's name.
    pub output: &'static str,
    /// State matrix of the open loop (inner loops closed).
    pub open_a: DMatrix<f64>,
    /// State matrix of the closed loop.
    pub closed_a: DMatrix<f64>,
    /// Input column of both (the loop's command, through its gain).
    pub b: DVector<f64>,
    /// Output row of both.
    pub c: DVector<f64>,
}

/// The whole closed loop of the rider with `gains` on `plant`.
pub fn closed_loop(plant: &LoopPlant, gains: &CrossoverGains) -> ClosedLoopSystem {
    let g = gains.values();
    let n = plant.n_states();
    let row = plant.feedback_row(&g, 4);
    let p_y = plant.products(&g)[4];
    let a = &plant.a - &plant.b * row.transpose();
    let m = 1 + plant.d.ncols();
    let mut b = DMatrix::zeros(n, m);
    b.set_column(0, &(&plant.b * p_y));
    for k in 0..plant.d.ncols() {
        b.set_column(k + 1, &plant.d.column(k));
    }
    let mut c = DMatrix::zeros(n + 2, n);
    let mut d = DMatrix::zeros(n + 2, m);
    for i in 0..n {
        c[(i, i)] = 1.0;
    }
    c.set_row(n, &plant.c[4].transpose());
    c.set_row(n + 1, &(-row.transpose()));
    d[(n + 1, 0)] = p_y;
    let mut input_names = vec!["commanded_lateral_position".to_string()];
    input_names.extend(plant.disturbance_names.iter().cloned());
    let mut output_names = plant.state_names.clone();
    output_names.push(OUTPUT_NAMES[4].to_string());
    output_names.push("rider_command".to_string());
    ClosedLoopSystem {
        a,
        b,
        c,
        d,
        state_names: plant.state_names.clone(),
        input_names,
        output_names,
    }
}

/// Each active loop's open and closed loop, innermost first.
pub fn loop_systems(plant: &LoopPlant, gains: &CrossoverGains) -> Vec<LoopSystem> {
    let g = gains.values();
    let p = plant.products(&g);
    let loops = plant.loops();
    loops
        .iter()
        .enumerate()
        .map(|(index, &j)| {
            let open_a = match index.checked_sub(1).and_then(|i| loops.get(i)) {
                Some(&inner) => plant.closed_matrix(&g, inner),
                None => plant.a.clone(),
            };
            LoopSystem {
                name: LOOP_NAMES[j],
                output: OUTPUT_NAMES[j],
                open_a,
                closed_a: plant.closed_matrix(&g, j),
                b: &plant.b * p[j],
                c: plant.c[j].clone(),
            }
        })
        .collect()
}
