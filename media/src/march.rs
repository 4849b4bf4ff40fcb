//! Transformed distance-estimator marching [Etter, Eq. 8–16].
//!
//! \[Etter\] "Developing an Algorithm for Visualizing Metamaterials" (../shared/paper).
//!
//! In the virtual space Φ⁻¹(Ω) the metric is Euclidean and rays are straight lines;
//! h = −f(Φ(x′))/‖DΦ(x′)‖ is an approximate distance estimator there [Etter, Eq. 12]
//! (‖·‖ the Frobenius norm by default, √(‖·‖₁‖·‖∞) or the 2-norm as options [Etter,
//! Eq. 15], or the second-order bound of [Etter, Eq. 16]). The march stops on a
//! *sign change* of f∘Φ (after at least `min_step`), then bisects: the cloak's inner
//! sphere is the image of the single point x′ = 0, where h → 0, and an `h < ε` stop
//! would report a false exit there (docs/design.md §3). The caller refracts into Ω first
//! and maps the direction with ω′ = DΦ⁻¹ ω [Etter, Eq. 13]; the exit is mapped back
//! with [Etter, Eq. 14].
//!
//! ```
//! use metarender_media::march::{march, MarchOptions, MarchStatus};
//! use metarender_media::transform::RadialCloak;
//! use metarender_media::sdf::Sdf;
//! use glam::DVec3;
//! let cloak = RadialCloak::pendry(0.5, 1.0);
//! let shell = Sdf::Shell { inner: 0.5, outer: 1.0 };
//! let x0 = DVec3::new(-0.8, 0.6, 0.0); // on r = R2 where Φ = I
//! let out = march(&cloak, &shell, x0, DVec3::X, &MarchOptions::default(), &mut |_, _| None).unwrap();
//! assert_eq!(out.status, MarchStatus::Exit);
//! assert!((out.x - DVec3::new(0.8, 0.6, 0.0)).length() < 1e-9); // invisible
//! ```

use crate::error::{MediaError, Point, Result};
use crate::sdf::Sdf;
use crate::transform::Transform;
use glam::{DMat3, DVec3};

/// The matrix norm bounding ‖DΦ‖₂ [Etter, Eq. 15].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum JacobianNorm {
    /// ‖J‖_F (the paper's choice).
    #[default]
    Frobenius,
    /// √(‖J‖₁ ‖J‖∞).
    L1Linf,
    /// ‖J‖₂ (the largest eigenvalue of JᵀJ, in closed form).
    Spectral,
}

impl JacobianNorm {
    /// The norm of `j`.
    pub fn of(self, j: &DMat3) -> f64 {
        match self {
            JacobianNorm::Frobenius => j.to_cols_array().iter().map(|v| v * v).sum::<f64>().sqrt(),
            JacobianNorm::L1Linf => {
                let col = (0..3)
                    .map(|c| j.col(c).abs().element_sum())
                    .fold(0.0, f64::max);
                let row = (0..3)
                    .map(|r| j.row(r).abs().element_sum())
                    .fold(0.0, f64::max);
                (col * row).sqrt()
            }
            JacobianNorm::Spectral => max_eigenvalue_sym(&(j.transpose() * *j)).max(0.0).sqrt(),
        }
    }
}

/// The largest eigenvalue of a symmetric 3×3 matrix, in closed form (the trigonometric
/// solution of the characteristic cubic, O. K. Smith, Comm. ACM 4 (1961) 168): no iteration.
fn max_eigenvalue_sym(m: &DMat3) -> f64 {
    let a = |i: usize, jj: usize| crate::transform::at(m, i, jj);
    let p1 = a(0, 1).powi(2) + a(0, 2).powi(2) + a(1, 2).powi(2);
    let q = (a(0, 0) + a(1, 1) + a(2, 2)) / 3.0;
    let p2 = (a(0, 0) - q).powi(2) + (a(1, 1) - q).powi(2) + (a(2, 2) - q).powi(2) + 2.0 * p1;
    let p = (p2 / 6.0).sqrt();
    if !(p > 0.0) {
        return q; // m = q I
    }
    let b = (*m - DMat3::from_diagonal(DVec3::splat(q))) * (1.0 / p);
    let r = (0.5 * b.determinant()).clamp(-1.0, 1.0);
    q + 2.0 * p * (r.acos() / 3.0).cos()
}

/// Options of [`march`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MarchOptions {
    /// Matrix norm for the distance estimator.
    pub norm: JacobianNorm,
    /// Use the second-order bound of [Etter, Eq. 16] (D²Φ available).
    pub second_order: bool,
    /// Smallest virtual step (crosses the cloak's singular point).
    pub min_step: f64,
    /// Largest virtual step (bounds the physical chord for geometry queries).
    pub max_step: f64,
    /// Width of the final bisection bracket (virtual units).
    pub tolerance: f64,
    /// Step budget; exhausting it gives `MaxSteps`.
    pub max_steps: usize,
    /// Record each step's physical end point.
    pub record_path: bool,
    /// How far (physical units) a chord given to the geometry callback may stray from the
    /// curved path Φ(x′(s)) it stands for; longer steps are split until their midpoints agree.
    pub chord_tolerance: f64,
}

impl Default for MarchOptions {
    fn default() -> Self {
        MarchOptions {
            norm: JacobianNorm::Frobenius,
            second_order: false,
            min_step: 1e-4,
            max_step: 0.1,
            tolerance: 1e-13,
            max_steps: 100_000,
            record_path: false,
            chord_tolerance: 1e-3,
        }
    }
}

/// How a march ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MarchStatus {
    /// Reached ∂Φ⁻¹(Ω).
    Exit,
    /// The geometry callback reported a hit on a chord.
    Hit,
    /// Budget exhausted.
    MaxSteps,
}

/// The result of [`march`].
#[derive(Debug, Clone, PartialEq)]
pub struct MarchResult {
    /// How it ended.
    pub status: MarchStatus,
    /// Final virtual point x′.
    pub x_virtual: DVec3,
    /// Final physical point Φ(x′) (for `Hit`, the hit point on the chord).
    pub x: DVec3,
    /// Final physical direction DΦ(x′) ω′ [Etter, Eq. 14] (not normalized).
    pub direction: DVec3,
    /// Steps taken.
    pub steps: usize,
    /// Physical step end points, if recorded.
    pub path: Vec<DVec3>,
}

/// Marches the virtual ray x′₀ + s ω′ (x′₀ = Φ⁻¹(entry)) through Φ⁻¹(Ω) until f∘Φ
/// changes sign. `on_chord(a, b)` receives each step's physical chord and returns the
/// fraction of a hit on it.
///
/// # Errors
/// Non-finite f∘Φ or a singular DΦ at a point the ray reached (the error names the
/// physical point).
pub fn march<T: Transform + ?Sized>(
    phi: &T,
    sdf: &Sdf,
    xv0: DVec3,
    wv: DVec3,
    opts: &MarchOptions,
    on_chord: &mut dyn FnMut(DVec3, DVec3) -> Option<f64>,
) -> Result<MarchResult> {
    march_among(phi, sdf, xv0, wv, opts, Some(on_chord))
}

/// [`march`] with the chord queries optional: with `None` (no surface inside Ω) the march
/// only locates the exit, and no step is split into chords.
///
/// # Errors
/// As [`march`].
pub(crate) fn march_among<T: Transform + ?Sized>(
    phi: &T,
    sdf: &Sdf,
    xv0: DVec3,
    wv: DVec3,
    opts: &MarchOptions,
    mut on_chord: Option<&mut dyn FnMut(DVec3, DVec3) -> Option<f64>>,
) -> Result<MarchResult> {
    let wv = wv.try_normalize().ok_or(MediaError::ZeroDirection)?;
    let at = |s: f64| xv0 + wv * s;
    let curve = |s: f64| phi.forward(at(s));
    let mut res = MarchResult {
        status: MarchStatus::MaxSteps,
        x_virtual: xv0,
        x: phi.forward(xv0),
        direction: DVec3::ZERO,
        steps: 0,
        path: Vec::new(),
    };
    let mut s = 0.0;
    // Φ and DΦ at the current point, computed once: the end of one step is the start of the
    // next
    let (mut xp, mut j) = phi.forward_jacobian(xv0);
    let mut f = sdf.eval(xp);
    for _ in 0..opts.max_steps {
        if !f.is_finite() || !j.is_finite() {
            // blame Φ if it (or DΦ) is not finite, else the SDF at the finite Φ(x′)
            let what = if xp.is_finite() && j.is_finite() {
                "sdf"
            } else {
                "phi"
            };
            return Err(MediaError::NonFinite {
                what,
                point: Point(xp),
            });
        }
        if crate::transform::is_singular(&j) {
            return Err(MediaError::SingularJacobian { point: Point(xp) });
        }
        // [Etter, Eq. 12]: h = −f(Φ(x′))/‖DΦ(x′)‖
        let nj = opts.norm.of(&j);
        let d = (-f).max(0.0);
        let mut h = if opts.second_order {
            // [Etter, Eq. 16]: ‖J‖h + ½‖D²Φ‖h² = −f, solved stably for h
            let hs = phi.hessian(at(s));
            let n2 = hs
                .iter()
                .map(|m| m.to_cols_array().iter().map(|v| v * v).sum::<f64>())
                .sum::<f64>()
                .sqrt();
            2.0 * d / (nj + (nj * nj + 2.0 * n2 * d).sqrt())
        } else {
            d / nj
        };
        h = h.clamp(opts.min_step, opts.max_step);
        let s1 = s + h;
        let (xp1, j1) = phi.forward_jacobian(at(s1));
        let f1 = sdf.eval(xp1);
        res.steps += 1;
        if f1 > 0.0 {
            // sign change: bisect [s, s1] to the crossing
            let (mut a, mut b) = (s, s1);
            while b - a > opts.tolerance {
                let m = 0.5 * (a + b);
                if m <= a || m >= b {
                    break;
                }
                if sdf.eval(curve(m)) > 0.0 {
                    b = m
                } else {
                    a = m
                }
            }
            let se = 0.5 * (a + b);
            let (xe, je) = phi.forward_jacobian(at(se));
            if let Some(c) = on_chord.as_deref_mut()
                && let Some((a, b, t)) = chords(&curve, (s, xp), (se, xe), opts, c)
            {
                return Ok(hit(res, a, b, t, opts));
            }
            res.status = MarchStatus::Exit;
            res.x_virtual = at(se);
            res.x = xe;
            // [Etter, Eq. 14]: ω_o = DΦ(x′_o) ω′
            res.direction = je * wv;
            if opts.record_path {
                res.path.push(xe);
            }
            return Ok(res);
        }
        if let Some(c) = on_chord.as_deref_mut()
            && let Some((a, b, t)) = chords(&curve, (s, xp), (s1, xp1), opts, c)
        {
            return Ok(hit(res, a, b, t, opts));
        }
        if opts.record_path {
            res.path.push(xp1);
        }
        s = s1;
        f = f1;
        xp = xp1;
        j = j1;
    }
    res.x_virtual = at(s);
    res.x = xp;
    res.direction = j * wv;
    Ok(res)
}

/// Hands the physical image of the virtual segment between `(s0, x0)` and `(s1, x1)` to
/// `on_chord` as straight chords, split in half until each chord's midpoint lies within
/// `opts.chord_tolerance` of the curve `curve(s)` (at most 2¹² pieces). Near the cloak's
/// singular centre one virtual step is a long arc around the cavity: a single straight chord
/// would cut through the cavity and hit what the cloak hides. Returns the first hit: the chord
/// it lies on and the fraction along it.
fn chords(
    curve: &dyn Fn(f64) -> DVec3,
    (s0, x0): (f64, DVec3),
    (s1, x1): (f64, DVec3),
    opts: &MarchOptions,
    on_chord: &mut dyn FnMut(DVec3, DVec3) -> Option<f64>,
) -> Option<(DVec3, DVec3, f64)> {
    fn split(
        curve: &dyn Fn(f64) -> DVec3,
        (s0, x0): (f64, DVec3),
        (s1, x1): (f64, DVec3),
        tol: f64,
        depth: u32,
        on_chord: &mut dyn FnMut(DVec3, DVec3) -> Option<f64>,
    ) -> Option<(DVec3, DVec3, f64)> {
        let sm = 0.5 * (s0 + s1);
        let xm = curve(sm);
        if depth < 12 && (xm - 0.5 * (x0 + x1)).length() > tol {
            return split(curve, (s0, x0), (sm, xm), tol, depth + 1, on_chord)
                .or_else(|| split(curve, (sm, xm), (s1, x1), tol, depth + 1, on_chord));
        }
        on_chord(x0, x1).map(|t| (x0, x1, t))
    }
    split(curve, (s0, x0), (s1, x1), opts.chord_tolerance, 0, on_chord)
}

fn hit(mut res: MarchResult, a: DVec3, b: DVec3, t: f64, opts: &MarchOptions) -> MarchResult {
    let t = t.clamp(0.0, 1.0);
    res.status = MarchStatus::Hit;
    res.x = a + (b - a) * t;
    res.direction = (b - a).normalize_or(DVec3::X);
    if opts.record_path {
        res.path.push(res.x);
    }
    res
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::transform::RadialCloak;

    #[test]
    fn cloak_centre_is_crossed_not_hit() {
        // a virtual ray passing at d = 1e-3 from x′ = 0 (physically grazing r = R1)
        // must exit on the far side, never "into the cavity"
        let cloak = RadialCloak::pendry(0.5, 1.0);
        let shell = Sdf::Shell {
            inner: 0.5,
            outer: 1.0,
        };
        for norm in [
            JacobianNorm::Frobenius,
            JacobianNorm::L1Linf,
            JacobianNorm::Spectral,
        ] {
            for second_order in [false, true] {
                let o = MarchOptions {
                    norm,
                    second_order,
                    ..Default::default()
                };
                let b = 1e-3;
                let x0 = DVec3::new(-(1.0f64 - b * b).sqrt(), b, 0.0);
                let r = march(&cloak, &shell, x0, DVec3::X, &o, &mut |_, _| None).unwrap();
                assert_eq!(r.status, MarchStatus::Exit);
                assert_close!(r.x, DVec3::new(-x0.x, b, 0.0), 1e-10);
                // (the direction inside, DΦ ω′, is refracted out by the medium; tested there)
            }
        }
    }

    #[test]
    fn chords_follow_the_arc_around_the_cloak_cavity() {
        // Regression: passing the singular centre with a minimum step, one virtual step is a
        // long arc around the cavity r < R1; its straight chord cut through the cavity and hit
        // the object the cloak hides. Every chord must now stay within the chord tolerance of
        // the path, so none comes closer to the centre than R1 − tolerance.
        let cloak = RadialCloak::pendry(0.5, 1.0);
        let shell = Sdf::Shell {
            inner: 0.5,
            outer: 1.0,
        };
        let o = MarchOptions::default();
        for b in [1e-2, 1e-3, 1e-5] {
            let x0 = DVec3::new(-(1.0f64 - b * b).sqrt(), b, 0.0);
            let mut closest = f64::INFINITY;
            let mut chords = 0;
            let mut segment = |a: DVec3, c: DVec3| {
                chords += 1;
                let d = c - a;
                let t = (-a.dot(d) / d.length_squared()).clamp(0.0, 1.0);
                closest = closest.min((a + t * d).length());
                None
            };
            let r = march(&cloak, &shell, x0, DVec3::X, &o, &mut segment).unwrap();
            assert_eq!(r.status, MarchStatus::Exit);
            assert!(
                closest >= 0.5 - 2.0 * o.chord_tolerance,
                "b = {b}: a chord came within {closest} of the centre ({chords} chords)"
            );
        }
    }

    #[test]
    fn spectral_norm_equals_power_iteration() {
        // the closed form against 500 power iterations on JᵀJ, for 1000 seeded random J
        let mut unit = crate::test_util::uniform(7);
        for _ in 0..1000 {
            let j = DMat3::from_cols_array(&std::array::from_fn(|_| unit()));
            let m = j.transpose() * j;
            let mut v = DVec3::new(0.577, 0.578, 0.579);
            let mut lam = 0.0;
            for _ in 0..500 {
                let w = m * v;
                lam = w.length();
                v = w / lam;
            }
            // power iteration converges from below, slowly when the top two eigenvalues are
            // close: the closed form is an eigenvalue (det(m − λI) = 0) and not below it
            let s = JacobianNorm::Spectral.of(&j);
            let l = s * s;
            let det = (m - DMat3::from_diagonal(DVec3::splat(l))).determinant();
            assert!(det.abs() <= 1e-12 * l.powi(3), "det {det:e} at λ = {l}");
            assert!(l >= lam - 1e-12 * l, "{l} < {lam}");
        }
    }

    #[test]
    fn norms_bound_the_spectral_norm() {
        let j = crate::transform::Linear::etter_eq37().a;
        let s = JacobianNorm::Spectral.of(&j);
        assert!(JacobianNorm::Frobenius.of(&j) >= s - 1e-12);
        assert!(JacobianNorm::L1Linf.of(&j) >= s - 1e-12);
        // the 2-norm of a rotation is 1
        assert_close!(
            JacobianNorm::Spectral.of(&DMat3::from_rotation_y(0.4)),
            1.0,
            1e-12
        );
    }
}
