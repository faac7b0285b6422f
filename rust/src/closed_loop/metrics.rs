//! The summary of a run, accumulated step by step in constant memory.
//!
//! Signs: d = +1 for a path whose first turn is to the right, −1 to the left,
//! 0 for a straight path; a quantity "out of the turn" is one of sign −d
//! (steer angle δ > 0 and steer torque > 0 to the right, e_y > 0 right of the
//! path).
//!
//! Counter-steering is measured over a window the path defines
//! ([`CounterSteerWindow`]), not relative to each signal's own peak: on the
//! detailed plant the rear wheel runs outside the path through the whole turn
//! (tyre slip), so its deviation never goes "into the turn" and a reference
//! to its peak into the turn found nothing.

use super::config::Status;

/// Fraction of the path's largest |curvature| beyond which the path turns
/// (see [`CounterSteerWindow`]).
pub const TURN_SIGNIFICANCE: f64 = 0.1;

/// Fraction of the first turn's steady lean the roll must reach into the
/// turn to end the counter-steering window: the bicycle has then turned in
/// decisively (half way to the lean of a steady turn on the first turn's
/// sharpest curvature).
pub const TURN_IN_FRACTION: f64 = 0.5;
/// Length of the final stretch over which steady values are averaged [s].
pub const STEADY_WINDOW: f64 = 3.0;

/// Tolerance of the linear range: the largest relative difference between a
/// linear plant's steady turns and the nonlinear bicycle's that the range allows.
pub const SMALL_ANGLE_ERROR: f64 = 0.02;

/// The largest |angle| [rad] up to which the linear plants describe the bicycle
/// to [`SMALL_ANGLE_ERROR`]: the nonlinear Whipple benchmark bicycle's steady
/// roll where its linear model's steady roll, steer angle or steer torque at the
/// same lateral acceleration first differs from the nonlinear one by 2 %, the
/// smallest over 4 and 7 m/s ([`crate::steady_turn::linear_range`];
/// docs/nonlinear.rst). It is the steer torque at 4 m/s, 2 % off at 0.0525 g
/// (roll 2.98°; roll and steer angle alone stay within 2 % up to 8.4°). Rounded
/// to 6 decimals; a test in `steady_turn` recomputes it and fails when they
/// differ by more than the rounding. A run whose roll or steer angle goes beyond
/// it is outside the range where the linearised plant describes the bicycle
/// (the steer angle is held to the same bound: it enters the linear models'
/// kinematics and front-frame geometry as the roll enters their gravity terms).
pub const SMALL_ANGLE_LIMIT: f64 = 0.051_993;

/// Summary of a run. Angles in rad, torques in N m, lengths in m.
#[derive(Debug, Clone, PartialEq)]
pub struct Metrics {
    /// How the run ended.
    pub status: Status,
    /// True when the run did not complete: the bicycle fell, the run
    /// diverged or the rider lost the path (a failed run either way).
    pub fell: bool,
    /// Time the run ended early: the fall, divergence or loss of the path [s].
    pub fall_time: Option<f64>,
    /// max |e_y| [m].
    pub max_lateral_deviation: f64,
    /// RMS of e_y over the run [m].
    pub rms_lateral_deviation: f64,
    /// max |applied steer torque| [N m] (0 when the rider does not steer).
    pub peak_steer_torque: f64,
    /// max |applied lean torque| [N m] (0 without a lean channel).
    pub peak_lean_torque: f64,
    /// max |roll| [rad].
    pub peak_roll: f64,
    /// max |steer| [rad] (0 for a plant without a steer angle).
    pub peak_steer: f64,
    /// Whether the run stayed where the linearised plant holds: peak roll and
    /// peak steer within [`SMALL_ANGLE_LIMIT`]. Not a fall: the run goes on.
    pub within_linear_range: bool,
    /// Mean lean of the whole bicycle–rider system over the last
    /// [`STEADY_WINDOW`] s [rad], signed; None unless the run completed.
    pub steady_roll: Option<f64>,
    /// The lean of a steady turn on the path's final curvature, atan(v² κ / g)
    /// [rad], signed like the roll (negative in a left turn).
    pub expected_steady_roll: f64,
    /// d: +1 when the path's first turn is to the right, −1 left, 0 straight.
    pub turn_direction: f64,
    /// Whether the run shows the counter-steering signature in the
    /// [`CounterSteerWindow`]: the rider applies steer torque out of the turn,
    /// the steer angle goes out of the turn and the rear contact point moves
    /// outward (None on a straight path; false for a rider without a steer
    /// channel, whose bicycle may still swing out of the turn by itself).
    pub counter_steer: Option<bool>,
    /// Largest out-of-turn steer angle, max(−d δ), in the
    /// [`CounterSteerWindow`] [rad] (≥ 0).
    pub counter_steer_angle: f64,
    /// Largest outward excursion of the rear contact point from the path,
    /// max(−d e_y), in the [`CounterSteerWindow`] [m] (≥ 0): the
    /// non-minimum-phase signature.
    pub outward_excursion: f64,
    /// The transient counter-steer torque: the largest out-of-turn applied steer
    /// torque, max(−d T_δ), beyond the out-of-turn part of the steady-turn torque
    /// (below the capsize speed the steady-turn torque itself points out of the
    /// turn) [N m] (≥ 0).
    pub counter_steer_torque: f64,
    /// The steady-turn steer torque, d times the mean applied steer torque over
    /// the last [`STEADY_WINDOW`] s [N m]: positive into the turn. None unless
    /// the run completed with a steer channel on a path that ends in a turn.
    pub steady_steer_torque: Option<f64>,
}

impl Metrics {
    /// The real-valued metrics as (name, value) pairs in a fixed order, the
    /// optional ones (steady roll and steer torque) where present: for
    /// comparing two runs metric by metric.
    pub fn named_values(&self) -> Vec<(&'static str, f64)> {
        let mut out = vec![
            ("max_lateral_deviation", self.max_lateral_deviation),
            ("rms_lateral_deviation", self.rms_lateral_deviation),
            ("peak_steer_torque", self.peak_steer_torque),
            ("peak_roll", self.peak_roll),
            ("peak_steer", self.peak_steer),
            ("counter_steer_angle", self.counter_steer_angle),
            ("outward_excursion", self.outward_excursion),
            ("counter_steer_torque", self.counter_steer_torque),
        ];
        out.extend(self.steady_roll.map(|x| ("steady_roll", x)));
        out.extend(self.steady_steer_torque.map(|x| ("steady_steer_torque", x)));
        out
    }
}

/// Where counter-steering is looked for, from the path and the rider: from
/// the time the rider first sees the path's first turn (where the path first
/// curves by more than [`TURN_SIGNIFICANCE`] of its largest |curvature|),
/// `start` = (arc length of its start) / v − preview time (at least 0), until
/// the roll first turns into the turn by `roll_in` = [`TURN_IN_FRACTION`] ×
/// atan(v² κ₁ / g), κ₁ the largest |curvature| of the first turn, or until
/// `end`, the time the first turn ends (its curvature falls back below the
/// significance; a lane change's first bend), whichever comes first.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CounterSteerWindow {
    /// Start of the window [s].
    pub start: f64,
    /// Latest end of the window [s] (infinite when the first turn never ends).
    pub end: f64,
    /// Roll into the turn, d φ, that ends the window [rad] (> 0).
    pub roll_in: f64,
}

impl CounterSteerWindow {
    /// No window (a straight path).
    pub const NONE: CounterSteerWindow = CounterSteerWindow {
        start: f64::INFINITY,
        end: f64::INFINITY,
        roll_in: f64::INFINITY,
    };
}

/// The values of one recorded time the metrics read.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Sample {
    pub time: f64,
    pub lateral_deviation: f64,
    pub roll: f64,
    pub steer: Option<f64>,
    pub steer_torque: Option<f64>,
    pub lean_torque: Option<f64>,
    /// Needed only where [`MetricsAccumulator::reads_system_lean`] says so.
    pub system_lean: f64,
}

/// Accumulates [`Metrics`] over the recorded times of a run.
#[derive(Debug, Clone)]
pub(crate) struct MetricsAccumulator {
    direction: f64,
    steady_from: f64,
    count: usize,
    max_lateral: f64,
    sum_squares: f64,
    peak_steer_torque: f64,
    peak_lean_torque: f64,
    peak_roll: f64,
    peak_steer: f64,
    max_out_torque: f64,
    steady_count: usize,
    steady_lean: f64,
    steady_torque: f64,
    window: CounterSteerWindow,
    /// 0 before the window, 1 in it, 2 after it.
    phase: u8,
    window_steer: f64,
    window_lateral: f64,
    window_torque: f64,
}

impl MetricsAccumulator {
    /// For a path whose first turn has direction `direction`, the
    /// counter-steering `window`, and a run that, if it completes, ends at
    /// `end_time` [s].
    pub fn new(direction: f64, window: CounterSteerWindow, end_time: f64) -> Self {
        MetricsAccumulator {
            direction,
            steady_from: end_time - STEADY_WINDOW - 1e-12,
            count: 0,
            max_lateral: 0.0,
            sum_squares: 0.0,
            peak_steer_torque: 0.0,
            peak_lean_torque: 0.0,
            peak_roll: 0.0,
            peak_steer: 0.0,
            max_out_torque: 0.0,
            steady_count: 0,
            steady_lean: 0.0,
            steady_torque: 0.0,
            window,
            phase: if direction == 0.0 { 2 } else { 0 },
            window_steer: 0.0,
            window_lateral: 0.0,
            window_torque: 0.0,
        }
    }

    /// Whether [`Self::push`] at time `t` reads the sample's `system_lean`.
    #[inline]
    pub fn reads_system_lean(&self, t: f64) -> bool {
        t >= self.steady_from
    }

    #[inline(always)]
    pub fn push(&mut self, s: &Sample) {
        // `raise` is f64::max for a running peak (a NaN leaves the peak as it
        // is, as max does) without max's NaN handling of the peak itself.
        #[inline(always)]
        fn raise(peak: &mut f64, x: f64) {
            if x > *peak {
                *peak = x;
            }
        }
        let d = self.direction;
        self.count += 1;
        raise(&mut self.max_lateral, s.lateral_deviation.abs());
        self.sum_squares += s.lateral_deviation * s.lateral_deviation;
        raise(&mut self.peak_roll, s.roll.abs());
        if let Some(torque) = s.lean_torque {
            raise(&mut self.peak_lean_torque, torque.abs());
        }
        if let Some(torque) = s.steer_torque {
            raise(&mut self.peak_steer_torque, torque.abs());
            raise(&mut self.max_out_torque, -d * torque);
        }
        if s.time >= self.steady_from {
            self.steady_count += 1;
            self.steady_lean += s.system_lean;
            self.steady_torque += s.steer_torque.unwrap_or(0.0);
        }
        if let Some(steer) = s.steer {
            raise(&mut self.peak_steer, steer.abs());
        }
        if self.phase == 0 && s.time >= self.window.start {
            self.phase = 1;
        }
        if self.phase == 1 {
            if d * s.roll >= self.window.roll_in || s.time > self.window.end {
                self.phase = 2;
            } else {
                if let Some(steer) = s.steer {
                    raise(&mut self.window_steer, -d * steer);
                }
                raise(&mut self.window_lateral, -d * s.lateral_deviation);
                if let Some(torque) = s.steer_torque {
                    raise(&mut self.window_torque, -d * torque);
                }
            }
        }
    }

    /// The metrics of a run that ended with `status` (at `fall_time`).
    pub fn finish(
        &self,
        status: Status,
        fall_time: Option<f64>,
        expected_steady_roll: f64,
        has_steer_channel: bool,
    ) -> Metrics {
        let d = self.direction;
        let completed = status == Status::Completed && self.steady_count > 0;
        let mean = |sum: f64| sum / self.steady_count as f64;
        // A path that ends straight has no steady turn.
        let steady_steer_torque =
            (completed && has_steer_channel && d != 0.0 && expected_steady_roll != 0.0)
                .then(|| d * mean(self.steady_torque));
        let turning = d != 0.0;
        let counter_steer_angle = if turning { self.window_steer } else { 0.0 };
        let outward_excursion = if turning { self.window_lateral } else { 0.0 };
        let counter_steer_torque = if turning && has_steer_channel {
            let steady_out = steady_steer_torque.map_or(0.0, |t| (-t).max(0.0));
            (self.max_out_torque - steady_out).max(0.0)
        } else {
            0.0
        };
        Metrics {
            status,
            fell: status != Status::Completed,
            fall_time,
            max_lateral_deviation: self.max_lateral,
            rms_lateral_deviation: if self.count > 0 {
                (self.sum_squares / self.count as f64).sqrt()
            } else {
                0.0
            },
            peak_steer_torque: self.peak_steer_torque,
            peak_lean_torque: self.peak_lean_torque,
            peak_roll: self.peak_roll,
            peak_steer: self.peak_steer,
            within_linear_range: self.peak_roll <= SMALL_ANGLE_LIMIT
                && self.peak_steer <= SMALL_ANGLE_LIMIT,
            steady_roll: completed.then(|| mean(self.steady_lean)),
            expected_steady_roll,
            turn_direction: d,
            counter_steer: turning.then_some(
                has_steer_channel
                    && self.window_torque > 0.0
                    && counter_steer_angle > 0.0
                    && outward_excursion > 0.0,
            ),
            counter_steer_angle,
            outward_excursion,
            counter_steer_torque,
            steady_steer_torque,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The window's definition read directly on a recorded run: the largest
    /// out-of-turn value of each signal from `start` until the roll first
    /// reaches `roll_in` into the turn or the time passes `end`.
    fn in_window(d: f64, w: &CounterSteerWindow, samples: &[Sample]) -> (f64, f64, f64) {
        let inside: Vec<&Sample> = samples
            .iter()
            .skip_while(|s| s.time < w.start)
            .take_while(|s| d * s.roll < w.roll_in && s.time <= w.end)
            .collect();
        let most = |f: &dyn Fn(&Sample) -> f64| inside.iter().fold(0.0_f64, |a, s| a.max(f(s)));
        (
            most(&|s| -d * s.steer.unwrap_or(0.0)),
            most(&|s| -d * s.lateral_deviation),
            most(&|s| -d * s.steer_torque.unwrap_or(0.0)),
        )
    }

    #[test]
    fn streamed_window_equals_the_definition() {
        // A swinging run: out of the turn, then in, then out again later (the
        // detailed plant's rear wheel outside the path in the arc).
        let samples: Vec<Sample> = (0..600)
            .map(|i| {
                let t = i as f64 * 0.01;
                Sample {
                    time: t,
                    lateral_deviation: -0.01 * (3.0 * t).sin() - 0.02 * (t > 4.0) as i32 as f64,
                    roll: 0.2 * (t - 1.0).max(0.0) - 0.05 * (5.0 * t).sin(),
                    steer: Some(0.01 * (2.0 * t).cos() - 0.012),
                    steer_torque: Some(-(4.0 * t).sin()),
                    lean_torque: None,
                    system_lean: 0.0,
                }
            })
            .collect();
        for d in [1.0, -1.0] {
            let flipped: Vec<Sample> = samples
                .iter()
                .map(|s| Sample {
                    lateral_deviation: d * s.lateral_deviation,
                    roll: d * s.roll,
                    steer: s.steer.map(|x| d * x),
                    steer_torque: s.steer_torque.map(|x| d * x),
                    ..*s
                })
                .collect();
            for w in [
                CounterSteerWindow {
                    start: 0.0,
                    end: f64::INFINITY,
                    roll_in: 0.1,
                },
                CounterSteerWindow {
                    start: 0.5,
                    end: f64::INFINITY,
                    roll_in: 0.3,
                },
                CounterSteerWindow {
                    start: 0.2,
                    end: 1.3,
                    roll_in: 10.0,
                },
                CounterSteerWindow {
                    start: 7.0,
                    end: f64::INFINITY,
                    roll_in: 0.1,
                },
            ] {
                let mut acc = MetricsAccumulator::new(d, w, 6.0);
                for s in &flipped {
                    acc.push(s);
                }
                let m = acc.finish(Status::Completed, None, 0.0, true);
                let (steer, lateral, torque) = in_window(d, &w, &flipped);
                assert_eq!(m.counter_steer_angle, steer, "{d} {w:?}");
                assert_eq!(m.outward_excursion, lateral, "{d} {w:?}");
                assert_eq!(
                    m.counter_steer,
                    Some(steer > 0.0 && lateral > 0.0 && torque > 0.0),
                    "{d} {w:?}"
                );
            }
        }
    }

    #[test]
    fn a_rider_without_steer_torque_does_not_counter_steer() {
        // The bicycle swings out of the turn by itself (lean-torque riding):
        // steer angle and rear wheel out, but no steer channel.
        let mut samples = right_turn(1.0);
        for s in &mut samples {
            s.steer_torque = None;
        }
        let m = accumulate(1.0, &samples).finish(Status::Completed, None, 0.25, false);
        assert!(m.counter_steer_angle > 0.0 && m.outward_excursion > 0.0);
        assert_eq!(m.counter_steer, Some(false));
        // Nor a steering rider whose torque never leaves the turn's side.
        let mut samples = right_turn(1.0);
        for s in &mut samples {
            s.steer_torque = s.steer_torque.map(f64::abs);
        }
        let m = accumulate(1.0, &samples).finish(Status::Completed, None, 0.25, true);
        assert_eq!(m.counter_steer, Some(false));
    }

    // Tests added for the cargo-mutants run (issue 12).

    /// Six recorded times of a right turn (d = +1) ending at 5 s, with the
    /// metrics worked out by hand from the definitions in [`Metrics`].
    fn right_turn(sign: f64) -> Vec<Sample> {
        let e_y = [0.0, -0.1, 0.2, 0.5, 0.4, 0.4];
        let roll = [0.0, -0.05, 0.1, 0.3, -0.35, 0.3];
        let steer = [0.0, -0.02, 0.01, 0.05, 0.04, 0.04];
        let torque = [0.0, -2.0, 1.0, 3.0, 2.0, 2.0];
        let lean = [0.0, 0.0, 0.1, 0.2, 0.3, 0.2];
        (0..6)
            .map(|i| Sample {
                time: i as f64,
                lateral_deviation: sign * e_y[i],
                roll: sign * roll[i],
                steer: Some(sign * steer[i]),
                steer_torque: Some(sign * torque[i]),
                lean_torque: None,
                system_lean: sign * lean[i],
            })
            .collect()
    }

    /// The window of [`right_turn`]: from the start until the roll is 0.1 into
    /// the turn (t = 2).
    const WINDOW: CounterSteerWindow = CounterSteerWindow {
        start: 0.0,
        end: f64::INFINITY,
        roll_in: 0.1,
    };

    fn accumulate(direction: f64, samples: &[Sample]) -> MetricsAccumulator {
        let window = if direction == 0.0 {
            CounterSteerWindow::NONE
        } else {
            WINDOW
        };
        let mut acc = MetricsAccumulator::new(direction, window, 5.0);
        for s in samples {
            acc.push(s);
        }
        acc
    }

    #[test]
    fn metrics_of_a_short_turn_worked_by_hand() {
        for d in [1.0, -1.0] {
            let acc = accumulate(d, &right_turn(d));
            let m = acc.finish(Status::Completed, None, d * 0.25, true);
            let close = |x: f64, want: f64| (x - want).abs() < 1e-12;
            assert_eq!(
                (m.status, m.fell, m.fall_time),
                (Status::Completed, false, None)
            );
            assert!(close(m.max_lateral_deviation, 0.5));
            // sqrt((0.01 + 0.04 + 0.25 + 0.16 + 0.16) / 6)
            assert!(close(m.rms_lateral_deviation, (0.62f64 / 6.0).sqrt()));
            assert!(close(m.peak_steer_torque, 3.0) && m.peak_lean_torque == 0.0);
            assert!(close(m.peak_roll, 0.35));
            // The last 3 s: t = 2, 3, 4, 5.
            assert!(close(m.steady_roll.expect("completed"), d * 0.2));
            assert!(close(m.steady_steer_torque.expect("a turn"), 2.0));
            assert_eq!((m.expected_steady_roll, m.turn_direction), (d * 0.25, d));
            // The roll reaches 0.1 into the turn at t = 2, closing the window;
            // before that the steer went 0.02 out of the turn, e_y 0.1 outward
            // and the torque 2 N m out.
            assert!(close(m.counter_steer_angle, 0.02), "{m:?}");
            assert!(close(m.outward_excursion, 0.1), "{m:?}");
            assert_eq!(m.counter_steer, Some(true));
            // The steady torque points into the turn: the whole 2 N m out.
            assert!(close(m.counter_steer_torque, 2.0), "{m:?}");
        }
    }

    #[test]
    fn metrics_of_falls_straight_paths_and_out_of_turn_steady_torques() {
        let samples = right_turn(1.0);
        let fell = accumulate(1.0, &samples).finish(Status::Fell, Some(4.5), 0.25, true);
        assert!(fell.fell && fell.fall_time == Some(4.5));
        assert_eq!((fell.steady_roll, fell.steady_steer_torque), (None, None));
        assert!((fell.counter_steer_torque - 2.0).abs() < 1e-12);
        // A run with no samples in the steady window is not steady.
        let short = accumulate(1.0, &samples[..2]).finish(Status::Completed, None, 0.25, true);
        assert_eq!((short.steady_roll, short.steady_steer_torque), (None, None));
        // Straight path: no turn direction, no counter-steer figures.
        let straight = accumulate(0.0, &samples).finish(Status::Completed, None, 0.0, true);
        assert_eq!(straight.counter_steer, None);
        assert_eq!(
            (straight.counter_steer_angle, straight.outward_excursion),
            (0.0, 0.0)
        );
        assert_eq!(
            (straight.counter_steer_torque, straight.steady_steer_torque),
            (0.0, None)
        );
        assert!((straight.rms_lateral_deviation - (0.62f64 / 6.0).sqrt()).abs() < 1e-12);
        // Below the capsize speed the steady-turn torque points out of the turn:
        // only the out-of-turn torque beyond it counts. Mean over t = 2..5 of
        // (1, -1, -1, -1) is -0.5, so 2 - 0.5 = 1.5.
        let mut out_of_turn = samples.clone();
        for (s, t) in out_of_turn
            .iter_mut()
            .zip([0.0, -2.0, 1.0, -1.0, -1.0, -1.0])
        {
            s.steer_torque = Some(t);
        }
        let m = accumulate(1.0, &out_of_turn).finish(Status::Completed, None, 0.25, true);
        assert!((m.steady_steer_torque.expect("a turn") + 0.5).abs() < 1e-12);
        assert!((m.counter_steer_torque - 1.5).abs() < 1e-12, "{m:?}");
        // Without a steer channel there is neither.
        let m = accumulate(1.0, &samples).finish(Status::Completed, None, 0.25, false);
        assert_eq!((m.counter_steer_torque, m.steady_steer_torque), (0.0, None));
        // A path that ends straight has no steady turn torque.
        let m = accumulate(1.0, &samples).finish(Status::Completed, None, 0.0, true);
        assert_eq!(m.steady_steer_torque, None);
        // Lean torques are tracked by magnitude.
        let mut leaning = samples.clone();
        leaning[3].lean_torque = Some(-4.0);
        leaning[4].lean_torque = Some(1.0);
        let m = accumulate(1.0, &leaning).finish(Status::Completed, None, 0.25, true);
        assert_eq!(m.peak_lean_torque, 4.0);
    }

    #[test]
    fn counter_steering_needs_both_signatures() {
        // The steer angle goes out of the turn first, but the rear contact point
        // never moves outward: no counter-steer signature (outward excursion 0).
        let mut samples = right_turn(1.0);
        for s in &mut samples {
            s.lateral_deviation = s.lateral_deviation.abs();
        }
        let m = accumulate(1.0, &samples).finish(Status::Completed, None, 0.25, true);
        assert!((m.counter_steer_angle - 0.02).abs() < 1e-12);
        assert_eq!(m.outward_excursion, 0.0);
        assert_eq!(m.counter_steer, Some(false));
        // Nor the converse: the rear contact point swings outward, but the
        // steer angle never leaves the turn's side.
        let mut samples = right_turn(1.0);
        for s in &mut samples {
            s.steer = s.steer.map(f64::abs);
        }
        let m = accumulate(1.0, &samples).finish(Status::Completed, None, 0.25, true);
        assert_eq!(m.counter_steer_angle, 0.0);
        assert!((m.outward_excursion - 0.1).abs() < 1e-12);
        assert_eq!(m.counter_steer, Some(false));
    }

    #[test]
    fn a_run_without_samples_has_zero_metrics_not_nans() {
        let m =
            MetricsAccumulator::new(1.0, WINDOW, 5.0).finish(Status::Fell, Some(0.0), 0.25, true);
        assert_eq!(m.rms_lateral_deviation, 0.0);
        assert_eq!((m.max_lateral_deviation, m.peak_roll), (0.0, 0.0));
        assert_eq!((m.steady_roll, m.steady_steer_torque), (None, None));
    }

    #[test]
    fn the_linear_range_flag_reads_the_peak_roll_and_steer() {
        let run = |roll: f64, steer: f64| {
            let mut acc = MetricsAccumulator::new(1.0, CounterSteerWindow::NONE, 5.0);
            for (i, scale) in [0.0, 1.0, 0.5].iter().enumerate() {
                acc.push(&Sample {
                    time: i as f64,
                    lateral_deviation: 0.0,
                    roll: -roll * scale,
                    steer: Some(-steer * scale),
                    steer_torque: Some(0.0),
                    lean_torque: None,
                    system_lean: 0.0,
                });
            }
            acc.finish(Status::Completed, None, 0.0, true)
        };
        let m = run(0.05, 0.03);
        assert!(m.within_linear_range && m.peak_steer == 0.03 && m.peak_roll == 0.05);
        assert!(run(SMALL_ANGLE_LIMIT, SMALL_ANGLE_LIMIT).within_linear_range);
        let beyond = SMALL_ANGLE_LIMIT * (1.0 + f64::EPSILON);
        assert!(!run(beyond, 0.0).within_linear_range);
        assert!(!run(0.0, beyond).within_linear_range);
        // Not a fall: the run completed.
        assert_eq!(run(0.7, 0.0).status, Status::Completed);
    }
}
