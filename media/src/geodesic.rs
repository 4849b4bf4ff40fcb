//! Geodesic integration inside a medium [Etter, Eq. 17].
//!
//! \[Etter\] "Developing an Algorithm for Visualizing Metamaterials" (../shared/paper).
//! \[HNW93\] Hairer, Nørsett & Wanner, Solving Ordinary Differential Equations I (1993),
//!         §II.4–5 (Dormand–Prince 5(4), step-size control, starting step).
//!
//! The first-order system d/ds (u, v) = (v, −Γ(v, v)) [Etter, Eq. 17] is integrated
//! with fixed-step RK4 (the paper's proposal) or adaptive Dormand–Prince 5(4) with
//! relative/absolute tolerances (the default). Each step's chord (start, end) goes
//! to the caller's geometry callback; a reported hit ends the integration. Leaving Ω
//! (f > 0) is located to `boundary_tol` by safeguarded Newton on the step fraction,
//! re-stepping from the last inside state (RK4) or on DOPRI5's continuous extension (no
//! overshoot).
//!
//! Near a singularity (the Eaton lens's centre, a cloak's inner sphere) the step is refined: a
//! step whose stages fail there (an index that is not finite, a singular Jacobian) is retried at
//! a quarter of its size, down to [`MIN_STEP`]; and the invariant g(v, v) is monitored, so that a
//! ray that lost accuracy (it drifted past `max_drift`) is integrated again from its start with
//! tolerances 1000 times tighter (RK4: a step 10 times smaller), up to [`REFINEMENTS`] times.
//! Rays that never come near one take the same steps as without it. Only a ray that none of this
//! carries is an error; a step budget turns hopeless rays into [`GeodesicStatus::MaxSteps`],
//! never a hang.
//!
//! ```
//! use metarender_media::geodesic::{integrate, GeodesicOptions, GeodesicStatus};
//! use metarender_media::metric::{Isotropic, Luneburg};
//! use metarender_media::sdf::Sdf;
//! use glam::DVec3;
//! let lens = Isotropic(Luneburg { radius: 1.0 });
//! let b: f64 = 0.5;
//! let x0 = DVec3::new(-(1.0 - b * b).sqrt(), b, 0.0);
//! let out = integrate(&lens, &Sdf::Sphere { radius: 1.0 }, x0, DVec3::X,
//!                     &GeodesicOptions::default(), &mut |_, _| None).unwrap();
//! assert_eq!(out.status, GeodesicStatus::Exit);
//! assert!((out.x - DVec3::X).length() < 1e-6); // the Luneburg focus
//! ```

use crate::error::{MediaError, Point, Result};
use crate::metric::Metric;
use crate::sdf::Sdf;
use glam::DVec3;

/// The integration scheme.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Stepper {
    /// Classical fixed-step RK4 with step `step` (affine parameter) [Etter, p. "I propose … RK4"].
    Rk4 {
        /// Step length in the affine parameter s.
        step: f64,
    },
    /// Adaptive Dormand–Prince 5(4) \[HNW93\].
    Dopri5 {
        /// Relative tolerance.
        rtol: f64,
        /// Absolute tolerance.
        atol: f64,
        /// Largest Euclidean chord per step (bounds tunnelling through thin geometry).
        max_step: f64,
    },
}

/// Options of [`integrate`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GeodesicOptions {
    /// The scheme.
    pub integrator: Stepper,
    /// Budget of steps (accepted and rejected); exhausting it gives `MaxSteps`.
    pub max_steps: usize,
    /// The located exit point is within this distance of ∂Ω, to first order
    /// ([`Sdf::first_order_distance`]).
    pub boundary_tol: f64,
    /// Record each step's end point.
    pub record_path: bool,
    /// Largest allowed relative drift of g(v, v): past it the ray is integrated again with
    /// tighter tolerances ([`GeodesicOptions::refined`]), and after [`REFINEMENTS`] of those it is
    /// an error.
    pub max_drift: f64,
}

/// How many times [`integrate`] integrates a ray again with [`GeodesicOptions::refined`] when
/// g(v, v) drifted past `max_drift`: a render's tolerance (1e-4 for a small image) becomes 1e-10,
/// enough for an Eaton lens's rays to 1e-5 of its centre (tests: `geodesic.rs`).
pub const REFINEMENTS: usize = 2;

/// The tightest relative tolerance [`GeodesicOptions::refined`] goes to (f64 resolves 1e-16).
const TIGHTEST: f64 = 1e-13;

impl GeodesicOptions {
    /// These options with a finer integration, for a ray that lost accuracy: DOPRI5's
    /// tolerances 1000 times tighter (not below 1e-13, its absolute one in proportion), RK4's step
    /// 10 times smaller; `None` when DOPRI5 is at that limit already.
    pub fn refined(&self) -> Option<GeodesicOptions> {
        let integrator = match self.integrator {
            Stepper::Rk4 { step } => Stepper::Rk4 { step: step * 0.1 },
            Stepper::Dopri5 {
                rtol,
                atol,
                max_step,
            } => {
                if !(rtol > TIGHTEST) {
                    return None;
                }
                let tighter = (rtol * 1e-3).max(TIGHTEST);
                Stepper::Dopri5 {
                    rtol: tighter,
                    atol: atol * (tighter / rtol),
                    max_step,
                }
            }
        };
        Some(GeodesicOptions {
            integrator,
            ..*self
        })
    }
}

impl Default for GeodesicOptions {
    fn default() -> Self {
        GeodesicOptions {
            integrator: Stepper::Dopri5 {
                rtol: 1e-9,
                atol: 1e-9,
                max_step: 0.25,
            },
            max_steps: 100_000,
            boundary_tol: 1e-12,
            record_path: false,
            max_drift: 1e-3,
        }
    }
}

/// How an integration ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GeodesicStatus {
    /// Left Ω at `x` with velocity `v`.
    Exit,
    /// The geometry callback reported a hit on the last chord; `x` is the hit point.
    Hit,
    /// The step budget ran out.
    MaxSteps,
}

/// The result of [`integrate`].
#[derive(Debug, Clone, PartialEq)]
pub struct GeodesicResult {
    /// How it ended.
    pub status: GeodesicStatus,
    /// Final position.
    pub x: DVec3,
    /// Final velocity (for `Hit`: the last chord's unit direction).
    pub v: DVec3,
    /// Accepted steps.
    pub steps: usize,
    /// Rejected steps.
    pub rejected: usize,
    /// Evaluations of the acceleration −Γ(v, v) (the metric with derivatives).
    pub evals: usize,
    /// max |g(v,v) − g(v₀,v₀)| / g(v₀,v₀) over accepted steps.
    pub max_drift: f64,
    /// Step end points, if recorded.
    pub path: Vec<DVec3>,
}

type State = [DVec3; 2];

/// The smallest step (affine parameter) that a rejected step is retried at; below it the ray
/// cannot be carried and the integration fails.
const MIN_STEP: f64 = 1e-15;

struct Rhs<'a, M: ?Sized> {
    metric: &'a M,
    evals: usize,
    /// g(v, v) at the last evaluated state (the invariant comes free with the metric).
    last_norm2: f64,
}

impl<M: Metric + ?Sized> Rhs<'_, M> {
    fn f(&mut self, y: &State) -> Result<State> {
        self.evals += 1;
        let (a, n2) = self.metric.accel_norm2(y[0], y[1])?;
        self.last_norm2 = n2;
        Ok([y[1], a])
    }
}

fn axpy(y: &State, h: f64, terms: &[(f64, &State)]) -> State {
    let mut out = *y;
    for (c, k) in terms {
        out[0] += k[0] * (h * c);
        out[1] += k[1] * (h * c);
    }
    out
}

fn rk4_step<M: Metric + ?Sized>(rhs: &mut Rhs<M>, y: &State, k1: &State, h: f64) -> Result<State> {
    let k2 = rhs.f(&axpy(y, h, &[(0.5, k1)]))?;
    let k3 = rhs.f(&axpy(y, h, &[(0.5, &k2)]))?;
    let k4 = rhs.f(&axpy(y, h, &[(1.0, &k3)]))?;
    Ok(axpy(
        y,
        h,
        &[
            (1. / 6., k1),
            (1. / 3., &k2),
            (1. / 3., &k3),
            (1. / 6., &k4),
        ],
    ))
}

/// The stages k1, k3, k4, k5, k6, k7 of a DOPRI5 step (k2 is not needed by the dense output).
type Stages = [State; 6];

/// One Dormand–Prince 5(4) step from y with derivative k1; returns (y5, error vector,
/// stages, with f(y5) = k7 last).
fn dopri5_step<M: Metric + ?Sized>(
    rhs: &mut Rhs<M>,
    y: &State,
    k1: &State,
    h: f64,
) -> Result<(State, State, Stages)> {
    let k2 = rhs.f(&axpy(y, h, &[(1. / 5., k1)]))?;
    let k3 = rhs.f(&axpy(y, h, &[(3. / 40., k1), (9. / 40., &k2)]))?;
    let k4 = rhs.f(&axpy(
        y,
        h,
        &[(44. / 45., k1), (-56. / 15., &k2), (32. / 9., &k3)],
    ))?;
    let k5 = rhs.f(&axpy(
        y,
        h,
        &[
            (19372. / 6561., k1),
            (-25360. / 2187., &k2),
            (64448. / 6561., &k3),
            (-212. / 729., &k4),
        ],
    ))?;
    let k6 = rhs.f(&axpy(
        y,
        h,
        &[
            (9017. / 3168., k1),
            (-355. / 33., &k2),
            (46732. / 5247., &k3),
            (49. / 176., &k4),
            (-5103. / 18656., &k5),
        ],
    ))?;
    let y5 = axpy(
        y,
        h,
        &[
            (35. / 384., k1),
            (500. / 1113., &k3),
            (125. / 192., &k4),
            (-2187. / 6784., &k5),
            (11. / 84., &k6),
        ],
    );
    let k7 = rhs.f(&y5)?;
    let err = axpy(
        &[DVec3::ZERO; 2],
        h,
        &[
            (71. / 57600., k1),
            (-71. / 16695., &k3),
            (71. / 1920., &k4),
            (-17253. / 339200., &k5),
            (22. / 525., &k6),
            (-1. / 40., &k7),
        ],
    );
    Ok((y5, err, [*k1, k3, k4, k5, k6, k7]))
}

/// The continuous extension of a DOPRI5 step at θ ∈ [0, 1] [HNW93, §II.6, "contd5"].
fn dopri5_dense(y0: &State, y1: &State, h: f64, k: &Stages, theta: f64) -> State {
    const D: [f64; 6] = [
        -12715105075. / 11282082432.,
        87487479700. / 32700410799.,
        -10690763975. / 1880347072.,
        701980252875. / 199316789632.,
        -1453857185. / 822651844.,
        69997945. / 29380423.,
    ];
    let t1 = 1.0 - theta;
    let mut out = *y0;
    for i in 0..2 {
        let r2 = y1[i] - y0[i];
        let r3 = k[0][i] * h - r2;
        let r4 = r2 - k[5][i] * h - r3;
        let r5 = (k[0][i] * D[0]
            + k[1][i] * D[1]
            + k[2][i] * D[2]
            + k[3][i] * D[3]
            + k[4][i] * D[4]
            + k[5][i] * D[5])
            * h;
        out[i] = y0[i] + (r2 + (r3 + (r4 + r5 * t1) * theta) * t1) * theta;
    }
    out
}

/// The scaled RMS error norm of [HNW93, Eq. II.4.11].
fn err_norm(err: &State, y0: &State, y1: &State, rtol: f64, atol: f64) -> f64 {
    let mut s = 0.0;
    for i in 0..2 {
        for c in 0..3 {
            let sc = atol + rtol * y0[i][c].abs().max(y1[i][c].abs());
            s += (err[i][c] / sc).powi(2);
        }
    }
    (s / 6.0).sqrt()
}

/// Integrates the geodesic from x0 ∈ ∂Ω (velocity v0, normalized as the caller wishes)
/// until it leaves the domain `sdf`, the callback reports a hit on a chord, or the
/// budget runs out. `on_chord(a, b)` returns the fraction in [0, 1] of a hit on a→b.
///
/// A ray whose g(v, v) drifts past `max_drift` is integrated again from the start with
/// [`GeodesicOptions::refined`] options, up to [`REFINEMENTS`] times (the chords of an attempt
/// that failed were given to `on_chord` and found no hit).
///
/// # Errors
/// The metric is not positive definite (or not finite, or its transform singular) where no step
/// down to [`MIN_STEP`] avoids it, g(v, v) drifts past `max_drift` at the finest integration
/// (the error names the point), or the adaptive step size underflowed.
pub fn integrate<M: Metric + ?Sized>(
    metric: &M,
    sdf: &Sdf,
    x0: DVec3,
    v0: DVec3,
    opts: &GeodesicOptions,
    on_chord: &mut dyn FnMut(DVec3, DVec3) -> Option<f64>,
) -> Result<GeodesicResult> {
    let mut opts = *opts;
    let mut result = integrate_once(metric, sdf, x0, v0, &opts, on_chord);
    for _ in 0..REFINEMENTS {
        if !matches!(result, Err(MediaError::InvariantDrift { .. })) {
            break;
        }
        let Some(finer) = opts.refined() else { break };
        opts = finer;
        result = integrate_once(metric, sdf, x0, v0, &opts, on_chord);
    }
    result
}

/// One integration of [`integrate`] with `opts`.
fn integrate_once<M: Metric + ?Sized>(
    metric: &M,
    sdf: &Sdf,
    x0: DVec3,
    v0: DVec3,
    opts: &GeodesicOptions,
    on_chord: &mut dyn FnMut(DVec3, DVec3) -> Option<f64>,
) -> Result<GeodesicResult> {
    let mut rhs = Rhs {
        metric,
        evals: 0,
        last_norm2: 0.0,
    };
    let mut y: State = [x0, v0];
    let n0 = metric.norm2(x0, v0);
    let mut res = GeodesicResult {
        status: GeodesicStatus::MaxSteps,
        x: x0,
        v: v0,
        steps: 0,
        rejected: 0,
        evals: 0,
        max_drift: 0.0,
        path: Vec::new(),
    };
    let mut k1 = rhs.f(&y)?;
    let mut h = match opts.integrator {
        Stepper::Rk4 { step } => step,
        Stepper::Dopri5 {
            rtol,
            atol,
            max_step,
        } => {
            // [HNW93, §II.4 "starting step size"]: d0 = ‖y0‖, d1 = ‖f(y0)‖ in the
            // scaled norm, an Euler trial step for d2 ≈ ‖f′‖, then h = min(100 h0, h1)
            let scaled = |a: &State, y: &State| -> f64 {
                let mut s = 0.0;
                for i in 0..2 {
                    for c in 0..3 {
                        let sc = atol + rtol * y[i][c].abs();
                        s += (a[i][c] / sc).powi(2);
                    }
                }
                (s / 6.0).sqrt()
            };
            let d0 = scaled(&y, &y);
            let d1 = scaled(&k1, &y);
            let h0 = if d0 < 1e-5 || d1 < 1e-5 {
                1e-6
            } else {
                0.01 * d0 / d1
            };
            let h0 = h0.min(max_step / y[1].length().max(1e-300));
            let d2 = match rhs.f(&axpy(&y, h0, &[(1.0, &k1)])) {
                Ok(k) => {
                    let diff = [k[0] - k1[0], k[1] - k1[1]];
                    scaled(&diff, &y) / h0
                }
                Err(_) => f64::INFINITY, // the probe left the valid region: stay small
            };
            let m = d1.max(d2);
            let h1 = if m <= 1e-15 {
                (h0 * 1e-3).max(1e-6)
            } else {
                (0.01 / m).powf(0.2)
            };
            let h0 = (100.0 * h0).min(h1);
            h0.min(max_step / y[1].length().max(1e-300))
        }
    };
    let mut attempts = 0usize;
    while attempts < opts.max_steps {
        attempts += 1;
        // one trial step
        let trial = match opts.integrator {
            Stepper::Rk4 { .. } => rk4_step(&mut rhs, &y, &k1, h).map(|y1| (y1, None)),
            Stepper::Dopri5 {
                rtol,
                atol,
                max_step,
            } => {
                h = h.min(max_step / y[1].length().max(1e-300));
                dopri5_step(&mut rhs, &y, &k1, h).map(|(y1, e, ks)| {
                    let en = err_norm(&e, &y, &y1, rtol, atol);
                    (y1, Some((en, ks)))
                })
            }
        };
        let (y1, control) = match trial {
            Ok(t) => t,
            Err(e) => {
                retry_smaller(&mut h, &mut res.rejected, e)?;
                continue;
            }
        };
        let mut k7 = None;
        if let Some((en, k)) = control {
            if !(en <= 1.0) {
                res.rejected += 1;
                let fac = if en.is_finite() {
                    (0.9 * en.powf(-0.2)).clamp(0.2, 1.0)
                } else {
                    0.2
                };
                h *= fac;
                if h < MIN_STEP {
                    return Err(MediaError::StepUnderflow { point: Point(y[0]) });
                }
                continue;
            }
            k7 = Some((en, k));
        }
        // accepted step y → y1; did it leave Ω?
        let f1 = sdf.eval(y1[0]);
        if !f1.is_finite() {
            return Err(MediaError::NonFinite {
                what: "sdf",
                point: Point(y1[0]),
            });
        }
        let (y_end, left) = if f1 > 0.0 {
            let dense = k7.as_ref().map(|(_, ks)| ks);
            (
                locate_exit(&mut rhs, opts, sdf, &y, &k1, h, &y1, dense)?,
                true,
            )
        } else {
            (y1, false)
        };
        res.steps += 1;
        // geometry query on this step's chord
        if let Some(t) = on_chord(y[0], y_end[0]) {
            let t = t.clamp(0.0, 1.0);
            res.status = GeodesicStatus::Hit;
            res.x = y[0] + (y_end[0] - y[0]) * t;
            res.v = (y_end[0] - y[0]).normalize_or(y[1].normalize_or(DVec3::X));
            res.evals = rhs.evals;
            if opts.record_path {
                res.path.push(res.x);
            }
            return Ok(res);
        }
        if opts.record_path {
            res.path.push(y_end[0]);
        }
        y = y_end;
        let check = |res: &mut GeodesicResult, n2: f64| {
            let drift = ((n2 - n0) / n0).abs();
            res.max_drift = res.max_drift.max(drift);
            if !(drift <= opts.max_drift) {
                return Err(MediaError::InvariantDrift {
                    drift,
                    allowed: opts.max_drift,
                    point: Point(y[0]),
                });
            }
            Ok(())
        };
        if left {
            check(&mut res, metric.norm2(y[0], y[1]))?;
            res.status = GeodesicStatus::Exit;
            break;
        }
        // the derivative at the new state (FSAL for DOPRI5) also gives g(v, v)
        if k7.is_none() {
            k1 = rhs.f(&y)?;
        }
        check(&mut res, rhs.last_norm2)?;
        // next step size
        if let Some((en, ks)) = k7 {
            k1 = ks[5];
            let fac = if en > 0.0 {
                (0.9 * en.powf(-0.2)).clamp(0.2, 5.0)
            } else {
                5.0
            };
            h *= fac;
        } else if let Stepper::Rk4 { step } = opts.integrator {
            // back towards the fixed step after retries nearer a singularity
            h = (2.0 * h).min(step);
        }
    }
    res.x = y[0];
    res.v = y[1];
    res.evals = rhs.evals;
    Ok(res)
}

/// A trial step that failed at a point: a stage probed outside Ω, into a singularity (an index
/// that is not finite, a singular Jacobian) or where the metric is not positive definite. It is
/// rejected and retried at a quarter of the size `h`; below [`MIN_STEP`], or for an error that
/// names no point, the error stands (it names the point).
fn retry_smaller(h: &mut f64, rejected: &mut usize, e: MediaError) -> Result<()> {
    *rejected += 1;
    *h *= 0.25;
    if *h < MIN_STEP || e.point().is_none() {
        return Err(e);
    }
    Ok(())
}

/// Finds the state where the step y0 → y1 (size h) crosses ∂Ω, by safeguarded
/// Newton on the step fraction θ with real sub-steps from y0 (so the result is as
/// accurate as the integrator), to |f| ≤ boundary_tol.
#[allow(clippy::too_many_arguments)]
fn locate_exit<M: Metric + ?Sized>(
    rhs: &mut Rhs<M>,
    opts: &GeodesicOptions,
    sdf: &Sdf,
    y0: &State,
    k1: &State,
    h: f64,
    y1: &State,
    dense: Option<&Stages>,
) -> Result<State> {
    let real = |rhs: &mut Rhs<M>, theta: f64| -> Result<State> {
        match opts.integrator {
            Stepper::Rk4 { .. } => rk4_step(rhs, y0, k1, theta * h),
            Stepper::Dopri5 { .. } => dopri5_step(rhs, y0, k1, theta * h).map(|r| r.0),
        }
    };
    let (theta, y) = match dense {
        // DOPRI5: find θ on the continuous extension (free), then take one real
        // sub-step there so the exit state has the integrator's full accuracy
        Some(ks) => {
            let (theta, _) = newton_on_fraction(opts, sdf, h, 1.0, *y1, |t| {
                Ok(dopri5_dense(y0, y1, h, ks, t))
            })?;
            (theta, real(rhs, theta)?)
        }
        None => (1.0, *y1),
    };
    newton_on_fraction(opts, sdf, h, theta, y, |t| real(rhs, t)).map(|r| r.1)
}

/// Safeguarded Newton on the step fraction θ for f(x(θ)) = 0, starting from the
/// state `y` at `theta`; d f/dθ = h ∇f · v. Returns (θ, state) within boundary_tol of ∂Ω to
/// first order ([`Sdf::first_order_distance`]: a tolerance on |f| would be a tolerance on the
/// distance times the factor by which an estimator under-estimates), or the best state found.
fn newton_on_fraction(
    opts: &GeodesicOptions,
    sdf: &Sdf,
    h: f64,
    mut theta: f64,
    mut y: State,
    mut at: impl FnMut(f64) -> Result<State>,
) -> Result<(f64, State)> {
    let (mut a, mut b) = (0.0f64, 1.0f64); // f(a) ≤ 0 < f(b)
    let mut best = (theta, y);
    let mut f_best = f64::INFINITY;
    for _ in 0..60 {
        let f = sdf.eval(y[0]);
        if f.abs() < f_best.abs() {
            best = (theta, y);
            f_best = f;
        }
        let grad = sdf.grad(y[0]);
        if Sdf::first_order_distance(f, grad) <= opts.boundary_tol {
            return Ok((theta, y));
        }
        if f > 0.0 {
            b = b.min(theta);
        } else {
            a = a.max(theta);
        }
        let slope = h * grad.dot(y[1]);
        let mut next = theta - f / slope;
        if !(next > a && next < b && next.is_finite()) {
            next = 0.5 * (a + b);
        }
        if (b - a) < 1e-15 {
            break;
        }
        theta = next;
        y = loop {
            match at(theta) {
                Ok(y) => break y,
                // a sub-step that fails beyond ∂Ω (e.g. in a cloak's cavity) is outside
                Err(e) if e.point().is_some_and(|p| sdf.eval(p) > 0.0) && b - a > 1e-15 => {
                    b = theta;
                    theta = 0.5 * (a + b);
                }
                Err(e) => return Err(e),
            }
        };
    }
    Ok(best)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metric::{ConstantMetric, Eaton, Isotropic, Luneburg, MaxwellFishEye};

    fn opts(i: Stepper) -> GeodesicOptions {
        GeodesicOptions {
            integrator: i,
            ..Default::default()
        }
    }
    const DP: Stepper = Stepper::Dopri5 {
        rtol: 1e-10,
        atol: 1e-10,
        max_step: 0.25,
    };

    #[test]
    fn luneburg_focus() {
        // oracle 4 (geometric part): entry at height b along +x leaves at (1, 0, 0)
        // going along −x₀; adaptive tolerance 1e-6, RK4 with h = 1e-3 also 1e-6
        let lens = Isotropic(Luneburg { radius: 1.0 });
        let sphere = Sdf::Sphere { radius: 1.0 };
        for b in [0.1, 0.3, 0.6, 0.9] {
            let x0 = DVec3::new(-(1.0f64 - b * b).sqrt(), b, 0.0);
            // inside, g(v,v) = 1 with n(x0) = 1
            for i in [DP, Stepper::Rk4 { step: 1e-3 }] {
                let r =
                    integrate(&lens, &sphere, x0, DVec3::X, &opts(i), &mut |_, _| None).unwrap();
                assert_eq!(r.status, GeodesicStatus::Exit);
                assert_close!(r.x, DVec3::X, 1e-6);
                assert_close!(r.v.normalize(), -x0, 1e-6);
                assert!(r.max_drift < 1e-8, "drift {}", r.max_drift);
                assert_close!(sphere.eval(r.x), 0.0, 1e-12); // no overshoot
            }
        }
    }

    #[test]
    fn eaton_reversal() {
        // oracle 5: (−√(1−b²), b, 0) going +x leaves at (−√(1−b²), −b, 0) going −x (1e-6)
        let lens = Isotropic(Eaton { radius: 1.0 });
        let sphere = Sdf::Sphere { radius: 1.0 };
        for b in [0.2, 0.5, 0.8, 0.95] {
            let x0 = DVec3::new(-(1.0f64 - b * b).sqrt(), b, 0.0);
            let r = integrate(&lens, &sphere, x0, DVec3::X, &opts(DP), &mut |_, _| None).unwrap();
            assert_eq!(r.status, GeodesicStatus::Exit);
            assert_close!(r.x, DVec3::new(x0.x, -b, 0.0), 1e-6);
            assert_close!(r.v.normalize(), -DVec3::X, 1e-6);
        }
        // a ray aimed at the centre (n → ∞) is a reported failure, not a hang
        let r = integrate(
            &lens,
            &sphere,
            -DVec3::X,
            DVec3::X,
            &GeodesicOptions {
                max_steps: 2000,
                ..opts(DP)
            },
            &mut |_, _| None,
        );
        match r {
            Ok(r) => {
                eprintln!(
                    "centre ray: {:?} at {} v {} after {} steps",
                    r.status, r.x, r.v, r.steps
                );
                // it terminates; if it claims an exit, the drift monitor flags the damage
                assert!(r.status != GeodesicStatus::Exit || r.max_drift > 1e-3 || r.x.x < 0.0);
            }
            Err(e) => eprintln!("centre ray: {e}"),
        }
    }

    #[test]
    fn fisheye_antipode() {
        // oracle 6: entering at Q (any direction) leaves at −Q (1e-6)
        let lens = Isotropic(MaxwellFishEye { radius: 1.0 });
        let sphere = Sdf::Sphere { radius: 1.0 };
        let q = DVec3::new(-0.6, 0.48, 0.64);
        for d in [
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(0.7, -0.3, -0.2),
            DVec3::new(0.3, 0.1, -0.9),
        ] {
            let d = d.normalize();
            if d.dot(q) >= 0.0 {
                continue;
            }
            let r = integrate(&lens, &sphere, q, d, &opts(DP), &mut |_, _| None).unwrap();
            assert_eq!(r.status, GeodesicStatus::Exit);
            assert_close!(r.x, -q, 1e-6);
        }
    }

    #[test]
    fn hit_and_budget() {
        let flat = ConstantMetric(glam::DMat3::IDENTITY);
        let sphere = Sdf::Sphere { radius: 1.0 };
        // the callback reports a hit on the plane x = 0
        let mut cb = |a: DVec3, b: DVec3| ((a.x < 0.0) != (b.x < 0.0)).then(|| a.x / (a.x - b.x));
        let r = integrate(&flat, &sphere, -DVec3::X, DVec3::X, &opts(DP), &mut cb).unwrap();
        assert_eq!(r.status, GeodesicStatus::Hit);
        assert_close!(r.x, DVec3::ZERO, 1e-12);
        let r = integrate(
            &flat,
            &sphere,
            -DVec3::X,
            DVec3::X,
            &GeodesicOptions {
                max_steps: 3,
                ..opts(Stepper::Rk4 { step: 0.01 })
            },
            &mut |_, _| None,
        )
        .unwrap();
        assert_eq!(r.status, GeodesicStatus::MaxSteps);
    }

    #[test]
    fn invariant_over_many_steps() {
        // g(v,v) drifts less than 1e-6 over 10k RK4 steps (a Luneburg chord)
        let lens = Isotropic(Luneburg { radius: 1000.0 });
        let sphere = Sdf::Sphere { radius: 1000.0 };
        let x0 = DVec3::new(-(1000.0f64 * 1000.0 - 250_000.0).sqrt(), 500.0, 0.0);
        let r = integrate(
            &lens,
            &sphere,
            x0,
            DVec3::X,
            &GeodesicOptions {
                max_steps: 10_000,
                ..opts(Stepper::Rk4 { step: 0.1 })
            },
            &mut |_, _| None,
        )
        .unwrap();
        assert_eq!(r.steps, 10_000);
        assert!(r.max_drift < 1e-6, "drift {}", r.max_drift);
    }

    /// DOPRI5 at a render's tolerance: 1.6e-4 is `PIXEL_FRACTION` of the pixel of a 32-pixel
    /// image 30° wide.
    const RENDER: GeodesicOptions = GeodesicOptions {
        integrator: Stepper::Dopri5 {
            rtol: 1.6e-4,
            atol: 1.6e-4,
            max_step: 0.25,
        },
        max_steps: 1_000_000,
        boundary_tol: 1e-12,
        record_path: false,
        max_drift: 1e-3,
    };

    #[test]
    fn rays_near_a_singularity_are_integrated_again_finer() {
        // Regression: at a render's tolerance, rays passing near the Eaton lens's centre
        // (n → ∞) or the smooth cloak's inner sphere (DΦ⁻¹ singular) drifted past `max_drift`
        // and stopped the whole render. They are integrated again, finer, and oracle 5 (the
        // Eaton lens sends every ray back, mirrored) and the cloak's invisibility hold to 1e-3.
        let lens = Isotropic(Eaton { radius: 1.0 });
        let sphere = Sdf::Sphere { radius: 1.0 };
        for b in [0.3, 1e-2, 1e-3, 1e-4, 1e-5] {
            let x0 = DVec3::new(-(1.0f64 - b * b).sqrt(), b, 0.0);
            let r = integrate(&lens, &sphere, x0, DVec3::X, &RENDER, &mut |_, _| None)
                .unwrap_or_else(|e| panic!("b = {b}: {e}"));
            assert_eq!(r.status, GeodesicStatus::Exit);
            assert_close!(r.x, DVec3::new(x0.x, -b, 0.0), 1e-3);
            assert_close!(r.v.normalize(), -DVec3::X, 1e-3);
        }
        let cloak = crate::metric::PushForward(crate::transform::RadialCloak::smooth(0.5, 1.0));
        let shell = Sdf::Shell {
            inner: 0.5,
            outer: 1.0,
        };
        for b in [0.3, 1e-2, 3e-3] {
            let x0 = DVec3::new(-(1.0f64 - b * b).sqrt(), b, 0.0);
            let r = integrate(&cloak, &shell, x0, DVec3::X, &RENDER, &mut |_, _| None)
                .unwrap_or_else(|e| panic!("b = {b}: {e}"));
            assert_eq!(r.status, GeodesicStatus::Exit);
            assert_close!(r.x, DVec3::new(-x0.x, b, 0.0), 1e-3);
            assert_close!(r.v.normalize(), DVec3::X, 1e-3);
        }
        // the ray through the centre itself meets n = ∞: no integration carries it, and the
        // error names a point at the centre
        let e = integrate(&lens, &sphere, -DVec3::X, DVec3::X, &RENDER, &mut |_, _| {
            None
        })
        .expect_err("the centre ray");
        assert!(matches!(e, MediaError::InvariantDrift { .. }), "{e}");
        assert!(e.point().unwrap().length() < 1e-6, "{e}");
    }

    #[test]
    fn refined_options_are_finer_down_to_a_limit() {
        let o = RENDER.refined().unwrap();
        assert_eq!(
            o.integrator,
            Stepper::Dopri5 {
                rtol: 1.6e-7,
                atol: 1.6e-4 * (1.6e-7 / 1.6e-4),
                max_step: 0.25
            }
        );
        assert_eq!(
            (o.max_steps, o.max_drift),
            (RENDER.max_steps, RENDER.max_drift)
        );
        let mut o = RENDER;
        let mut n = 0;
        while let Some(finer) = o.refined() {
            o = finer;
            n += 1;
        }
        assert!(matches!(o.integrator, Stepper::Dopri5 { rtol, .. } if rtol == 1e-13));
        assert_eq!(n, 4); // 1.6e-7, 1.6e-10, 1.6e-13, 1e-13
        let rk = opts(Stepper::Rk4 { step: 1e-3 }).refined().unwrap();
        assert_eq!(rk.integrator, Stepper::Rk4 { step: 1e-4 });
    }

    #[test]
    fn the_exit_is_located_in_distance_for_an_sdf_far_under_it() {
        // Regression: the exit was located to |f| ≤ boundary_tol, which for `1e-9*(r - 1)` is
        // a distance of 1e-3. The exit point through the under-estimator is the exact one's.
        let lens = Isotropic(Luneburg { radius: 1.0 });
        let under = Sdf::Expr(metarender_expr::Expr::parse("1e-9*(r - 1)").unwrap());
        let exact = Sdf::Sphere { radius: 1.0 };
        for b in [0.2, 0.7] {
            let x0 = DVec3::new(-(1.0f64 - b * b).sqrt(), b, 0.0);
            let go = |sdf: &Sdf| {
                integrate(&lens, sdf, x0, DVec3::X, &opts(DP), &mut |_, _| None).unwrap()
            };
            let (u, e) = (go(&under), go(&exact));
            assert_eq!(u.status, GeodesicStatus::Exit);
            assert_close!(u.x.length(), 1.0, 1e-11);
            assert_close!(u.x, e.x, 1e-9);
        }
    }
}
