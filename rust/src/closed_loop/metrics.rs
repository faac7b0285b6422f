//! The summary of a run, accumulated step by step in constant memory.
//!
//! Signs: d = +1 for a path whose first turn is to the right, −1 to the left,
//! 0 for a straight path; a quantity "out of the turn" is one of sign −d
//! (steer angle δ > 0 and steer torque > 0 to the right, e_y > 0 right of the
//! path).

use super::config::Status;

/// Fraction of a signal's peak into the turn beyond which it has "turned".
pub const TURN_SIGNIFICANCE: f64 = 0.1;
/// Length of the final stretch over which steady values are averaged [s].
pub const STEADY_WINDOW: f64 = 3.0;

/// Summary of a run. Angles in rad, torques in N m, lengths in m.
#[derive(Debug, Clone, PartialEq)]
pub struct Metrics {
    /// How the run ended.
    pub status: Status,
    /// True when the bicycle fell or the run diverged.
    pub fell: bool,
    /// Time of the fall or divergence [s].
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
    /// Mean lean of the whole bicycle–rider system over the last
    /// [`STEADY_WINDOW`] s [rad], signed; None unless the run completed.
    pub steady_roll: Option<f64>,
    /// The lean of a steady turn on the path's final curvature, atan(v² κ / g)
    /// [rad], signed like the roll (negative in a left turn).
    pub expected_steady_roll: f64,
    /// d: +1 when the path's first turn is to the right, −1 left, 0 straight.
    pub turn_direction: f64,
    /// Whether the run shows the counter-steering signature: the steer angle
    /// goes out of the turn and the rear contact point moves outward before
    /// they turn in (None on a straight path).
    pub counter_steer: Option<bool>,
    /// Largest out-of-turn steer angle, max(−d δ), before d δ first exceeds
    /// [`TURN_SIGNIFICANCE`] of its peak [rad] (≥ 0).
    pub counter_steer_angle: f64,
    /// Largest outward excursion of the rear contact point from the path,
    /// max(−d e_y), before d e_y first exceeds [`TURN_SIGNIFICANCE`] of its
    /// peak [m] (≥ 0): the non-minimum-phase signature.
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

/// Streams the largest out-of-turn value of a signal s (signed into the turn)
/// before s first exceeds a fraction of its final peak, in memory that grows
/// only with the number of growing oscillations.
///
/// The first time s exceeds a threshold θ is a time at which s sets a new peak.
/// At each new peak v the running out-of-turn maximum o is recorded as (v, o);
/// for the final threshold θ the answer is o of the first record with v > θ.
/// Records with equal o merge, and records at or below the fraction of the
/// current peak can no longer be the answer.
#[derive(Debug, Clone, Default)]
struct BeforeTurn {
    peak: f64,
    out: f64,
    records: Vec<(f64, f64)>,
}

impl BeforeTurn {
    fn with_capacity(capacity: usize) -> Self {
        BeforeTurn {
            peak: 0.0,
            out: 0.0,
            records: Vec::with_capacity(capacity),
        }
    }

    #[inline]
    fn push(&mut self, s: f64) {
        if s > self.peak {
            self.peak = s;
            match self.records.last_mut() {
                Some(last) if last.1 == self.out => last.0 = s,
                _ => self.records.push((s, self.out)),
            }
            let floor = TURN_SIGNIFICANCE * s;
            let stale = self.records.iter().take_while(|r| r.0 <= floor).count();
            if stale > 0 {
                self.records.drain(..stale);
            }
        }
        if -s > self.out {
            self.out = -s;
        }
    }

    fn value(&self) -> f64 {
        if self.peak <= 0.0 {
            return self.out;
        }
        let threshold = TURN_SIGNIFICANCE * self.peak;
        self.records
            .iter()
            .find(|r| r.0 > threshold)
            .map_or(self.out, |r| r.1)
    }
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
    max_out_torque: f64,
    steady_count: usize,
    steady_lean: f64,
    steady_torque: f64,
    steer_angle: BeforeTurn,
    lateral: BeforeTurn,
}

impl MetricsAccumulator {
    /// For a path whose first turn has direction `direction` and a run that, if
    /// it completes, ends at `end_time` [s].
    pub fn new(direction: f64, end_time: f64) -> Self {
        MetricsAccumulator {
            direction,
            steady_from: end_time - STEADY_WINDOW - 1e-12,
            count: 0,
            max_lateral: 0.0,
            sum_squares: 0.0,
            peak_steer_torque: 0.0,
            peak_lean_torque: 0.0,
            peak_roll: 0.0,
            max_out_torque: 0.0,
            steady_count: 0,
            steady_lean: 0.0,
            steady_torque: 0.0,
            steer_angle: BeforeTurn::with_capacity(16),
            lateral: BeforeTurn::with_capacity(16),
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
        if d != 0.0 {
            if let Some(steer) = s.steer {
                self.steer_angle.push(d * steer);
            }
            self.lateral.push(d * s.lateral_deviation);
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
        let counter_steer_angle = if turning {
            self.steer_angle.value().max(0.0)
        } else {
            0.0
        };
        let outward_excursion = if turning {
            self.lateral.value().max(0.0)
        } else {
            0.0
        };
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
            steady_roll: completed.then(|| mean(self.steady_lean)),
            expected_steady_roll,
            turn_direction: d,
            counter_steer: turning.then_some(counter_steer_angle > 0.0 && outward_excursion > 0.0),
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

    /// The definition read directly: the largest −s before s first exceeds the
    /// fraction of its peak.
    fn before_turn(signal: &[f64]) -> f64 {
        let peak = signal.iter().fold(0.0_f64, |a, &x| a.max(x));
        let end = signal
            .iter()
            .position(|&x| peak > 0.0 && x > TURN_SIGNIFICANCE * peak)
            .unwrap_or(signal.len());
        signal[..end].iter().fold(0.0_f64, |a, &x| a.max(-x))
    }

    #[test]
    fn streamed_before_turn_equals_the_definition() {
        let signals: [Vec<f64>; 5] = [
            vec![0.0, -0.5, -1.0, -0.2, 2.0, 3.0, 1.0],
            vec![0.0, 0.05, -0.3, 0.2, -0.6, 0.4, -0.9, 1.0, 8.0, -2.0],
            vec![-1.0, -2.0, -0.5],
            (0..500)
                .map(|i| (i as f64 * 0.3).sin() * (i as f64 * 0.02).exp())
                .collect(),
            (0..500)
                .map(|i| (i as f64 * 0.7).cos() * (1.0 + i as f64) - 40.0 * (i > 300) as i32 as f64)
                .collect(),
        ];
        for signal in &signals {
            let mut streamed = BeforeTurn::with_capacity(2);
            for &x in signal {
                streamed.push(x);
            }
            assert_eq!(streamed.value(), before_turn(signal), "{signal:?}");
        }
        // The same at any scale of the signal (steer angles of milliradians,
        // lateral deviations of metres): the significance is relative.
        for scale in [1e-4, 1e-2, 1e3] {
            for signal in &signals {
                let scaled: Vec<f64> = signal.iter().map(|x| x * scale).collect();
                let mut streamed = BeforeTurn::with_capacity(2);
                for &x in &scaled {
                    streamed.push(x);
                }
                let want = before_turn(&scaled);
                assert!(
                    (streamed.value() - want).abs() <= 1e-15 * want,
                    "{scale}: {signal:?}"
                );
            }
        }
        // Records at or below the fraction of the peak are dropped: a signal whose
        // swings grow by 4 each time keeps at most two, not one per swing.
        let swings: Vec<f64> = (0..400).map(|k| (-2.0f64).powi(k) * 1e-3).collect();
        let mut growing = BeforeTurn::with_capacity(2);
        for (k, &x) in swings.iter().enumerate() {
            growing.push(x);
            assert!(growing.records.len() <= 2, "{k}: {:?}", growing.records);
        }
        assert_eq!(growing.value(), before_turn(&swings));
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

    fn accumulate(direction: f64, samples: &[Sample]) -> MetricsAccumulator {
        let mut acc = MetricsAccumulator::new(direction, 5.0);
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
            // Into the turn the steer angle first exceeds 10 % of its peak 0.05 at
            // t = 2; before that it went 0.02 out of the turn. Likewise e_y: peak
            // 0.5, first above 0.05 at t = 2, 0.1 outward before.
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
        let m = MetricsAccumulator::new(1.0, 5.0).finish(Status::Fell, Some(0.0), 0.25, true);
        assert_eq!(m.rms_lateral_deviation, 0.0);
        assert_eq!((m.max_lateral_deviation, m.peak_roll), (0.0, 0.0));
        assert_eq!((m.steady_roll, m.steady_steer_torque), (None, None));
    }
}
