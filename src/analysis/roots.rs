//! Root finding on a bracket: Brent's method (inverse quadratic interpolation, secant and bisection).
//! Used where one evaluation is cheap (Weibull likelihood equations) and where it is a whole simulation
//! (the link stiffness that reproduces a measured shell stiffness), so it counts its evaluations.

/// A root found by [`brent`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Root {
    /// Abscissa of the root.
    pub x: f64,
    /// f at `x`.
    pub value: f64,
    /// Function evaluations, the two bracket ends included.
    pub evaluations: usize,
}

/// Why [`brent`] found no root.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum RootError {
    /// f(a) and f(b) have the same sign.
    #[error("f({a:e}) = {fa:e} and f({b:e}) = {fb:e} have the same sign: no root bracketed")]
    NotBracketed { a: f64, b: f64, fa: f64, fb: f64 },
    /// f returned NaN.
    #[error("f({0:e}) is not a number")]
    NotANumber(f64),
    /// Not converged within the evaluation budget; the best point so far.
    #[error("no convergence in {evaluations} evaluations (best x = {x:e}, f = {value:e})")]
    NoConvergence {
        x: f64,
        value: f64,
        evaluations: usize,
    },
}

/// For callers whose errors are one-line strings.
impl From<RootError> for String {
    fn from(e: RootError) -> Self {
        e.to_string()
    }
}

/// Brent's method on [a, b] (R. P. Brent, Algorithms for Minimization without Derivatives, 1973, ch. 4).
/// Stops when |f(x)| <= `f_tol` or the bracket is narrower than `x_tol`, after at most `max_evaluations`
/// evaluations of `f`. `f` may fail (a simulation that cannot run): its error is returned as is.
pub fn brent<E: From<RootError>>(
    mut f: impl FnMut(f64) -> Result<f64, E>,
    a: f64,
    b: f64,
    x_tol: f64,
    f_tol: f64,
    max_evaluations: usize,
) -> Result<Root, E> {
    let mut evaluations = 0;
    let mut eval = |x: f64| -> Result<f64, E> {
        evaluations += 1;
        let v = f(x)?;
        if v.is_nan() {
            return Err(RootError::NotANumber(x).into());
        }
        Ok(v)
    };
    let (mut a, mut b) = (a, b);
    let (mut fa, mut fb) = (eval(a)?, eval(b)?);
    if fa.abs() <= f_tol {
        return Ok(Root {
            x: a,
            value: fa,
            evaluations: 2,
        });
    }
    if fb.abs() <= f_tol {
        return Ok(Root {
            x: b,
            value: fb,
            evaluations: 2,
        });
    }
    if fa.signum() == fb.signum() {
        return Err(RootError::NotBracketed { a, b, fa, fb }.into());
    }
    // b is the best estimate, a the previous one, c the far end of the bracket [b, c].
    let (mut c, mut fc) = (a, fa);
    let mut d = b - a;
    let mut e = d;
    let mut n = 2;
    loop {
        if fb.signum() == fc.signum() {
            c = a;
            fc = fa;
            d = b - a;
            e = d;
        }
        if fc.abs() < fb.abs() {
            (a, b, c) = (b, c, b);
            (fa, fb, fc) = (fb, fc, fb);
        }
        let tol = 2.0 * f64::EPSILON * b.abs() + 0.5 * x_tol;
        let m = 0.5 * (c - b);
        if m.abs() <= tol || fb.abs() <= f_tol {
            return Ok(Root {
                x: b,
                value: fb,
                evaluations: n,
            });
        }
        if n >= max_evaluations {
            return Err(RootError::NoConvergence {
                x: b,
                value: fb,
                evaluations: n,
            }
            .into());
        }
        if e.abs() >= tol && fa.abs() > fb.abs() {
            let s = fb / fa;
            let (mut p, mut q) = if a == c {
                (2.0 * m * s, 1.0 - s)
            } else {
                let q = fa / fc;
                let r = fb / fc;
                (
                    s * (2.0 * m * q * (q - r) - (b - a) * (r - 1.0)),
                    (q - 1.0) * (r - 1.0) * (s - 1.0),
                )
            };
            if p > 0.0 {
                q = -q;
            } else {
                p = -p;
            }
            if 2.0 * p < (3.0 * m * q - (tol * q).abs()).min((e * q).abs()) {
                e = d;
                d = p / q;
            } else {
                d = m;
                e = m;
            }
        } else {
            d = m;
            e = m;
        }
        a = b;
        fa = fb;
        b += if d.abs() > tol { d } else { tol.copysign(m) };
        fb = eval(b)?;
        n += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ok(f: impl Fn(f64) -> f64) -> impl FnMut(f64) -> Result<f64, RootError> {
        move |x| Ok(f(x))
    }

    #[test]
    fn finds_the_cube_root_of_two() {
        let r = brent(ok(|x| x * x * x - 2.0), 0.0, 2.0, 1e-14, 0.0, 100).unwrap();
        assert!((r.x - 2f64.cbrt()).abs() < 1e-12, "{r:?}");
        assert!(r.evaluations < 15, "{r:?}");
    }

    #[test]
    fn converges_on_a_flat_and_steep_function() {
        // exp(20 x) - 1: secant steps overshoot; Brent falls back to bisection and still converges.
        let r = brent(ok(|x| (20.0 * x).exp() - 1.0), -1.0, 3.0, 1e-12, 0.0, 200).unwrap();
        assert!(r.x.abs() < 1e-10, "{r:?}");
    }

    #[test]
    fn stops_at_the_function_tolerance() {
        let r = brent(ok(|x| x - 0.3), 0.0, 1.0, 0.0, 1e-3, 100).unwrap();
        assert!((r.x - 0.3).abs() <= 1e-3);
    }

    #[test]
    fn refuses_a_bracket_without_sign_change() {
        let e = brent(ok(|x| x * x + 1.0), -1.0, 1.0, 1e-9, 0.0, 50).unwrap_err();
        assert!(matches!(e, RootError::NotBracketed { .. }), "{e}");
    }

    #[test]
    fn reports_the_budget() {
        // A triple root: interpolation converges slowly, so 4 evaluations cannot reach 1e-15.
        let e = brent(
            ok(|x| (x - 0.123456789f64).powi(3)),
            0.0,
            1e6,
            1e-15,
            0.0,
            4,
        )
        .unwrap_err();
        assert!(
            matches!(e, RootError::NoConvergence { evaluations: 4, .. }),
            "{e}"
        );
    }
}
