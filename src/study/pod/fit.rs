//! MIL-HDBK-1823A's POD models fitted by maximum likelihood: â vs a (a
//! censored linear regression of ln â on ln a) and hit/miss (a binomial GLM in
//! ln a), the POD curve each implies, and bounds on a_p.
//!
//! Both models end in the same curve POD(a) = F((ln a − μ)/σ) ([`PodCurve`]),
//! so a_p = exp(μ + F⁻¹(p)·σ) and its Wald bound come from one place; the
//! hit/miss fit adds the likelihood-ratio bound ([`lr_upper_ln_a_p`]).

use nalgebra::{Matrix3, Vector3};
use serde::Serialize;

use crate::study::dist;

/// Why a fit or a bound has no answer.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FitError {
    /// The two inputs have different lengths.
    #[error("{a} sizes but {responses} responses")]
    LengthMismatch { a: usize, responses: usize },
    /// Fewer points than the model has parameters.
    #[error("{got} points, at least {need} needed")]
    TooFewPoints { got: usize, need: usize },
    /// A NaN or infinite size, response or floor (−∞ is allowed for a
    /// response at or below the floor: ln 0).
    #[error("a size, response or floor is not finite")]
    NonFinite,
    /// Every ln a is the same: no slope can be fitted.
    #[error("every ln a is the same: no slope can be fitted")]
    NoSpread,
    /// The uncensored points lie exactly on a line: τ̂ = 0.
    #[error("the points lie exactly on a line: no scatter to fit")]
    PerfectFit,
    /// Every response is at or below the floor.
    #[error("every response is censored at the floor")]
    AllCensored,
    /// One class is empty, or the hits and misses do not overlap in ln a
    /// (complete or quasi-complete separation): the likelihood has no maximum.
    #[error("hits and misses are separated in ln a: no maximum-likelihood fit exists")]
    Separated,
    /// Newton or IRLS did not converge.
    #[error("not converged after {iterations} iterations")]
    NotConverged { iterations: usize },
    /// The information matrix at the optimum is singular.
    #[error("singular information matrix: the parameters are not identified")]
    SingularInformation,
    /// POD needs a response that grows with size (β₁ > 0).
    #[error("slope {beta1} ≤ 0: POD does not grow with size")]
    NonPositiveSlope { beta1: f64 },
    /// A probability or confidence level outside its range.
    #[error("probability {value} outside its range")]
    BadProbability { value: f64 },
    /// The fit passed in is not this link's fit of these data.
    #[error("the fit is not this link's fit of these data")]
    FitMismatch,
    /// The likelihood-ratio confidence set of a_p has no upper end within
    /// the searched range (past the data by ten σ): report it, don't guess.
    #[error("the likelihood-ratio bound on a_p is unbounded within the data")]
    Unbounded,
}

/// The link F of a POD curve POD(a) = F((ln a − μ)/σ): the logistic or the
/// standard normal CDF (â vs a always gives the normal).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Link {
    Logit,
    Probit,
}

impl Link {
    /// F(z).
    pub fn cdf(&self, z: f64) -> f64 {
        match self {
            Link::Logit => 1.0 / (1.0 + (-z).exp()),
            Link::Probit => dist::cdf(z),
        }
    }

    /// F⁻¹(p).
    pub fn quantile(&self, p: f64) -> f64 {
        match self {
            Link::Logit => p.ln() - (-p).ln_1p(),
            Link::Probit => dist::quantile(p),
        }
    }

    /// The density f = F′.
    pub fn pdf(&self, z: f64) -> f64 {
        match self {
            Link::Logit => self.cdf(z) * self.cdf(-z),
            Link::Probit => dist::pdf(z),
        }
    }

    /// ln F(z), finite in the lower tail.
    fn ln_cdf(&self, z: f64) -> f64 {
        match self {
            Link::Logit => -softplus(-z),
            Link::Probit => dist::ln_cdf(z),
        }
    }

    /// h(z) = f(z)/F(z) = (ln F)′ and h′(z) (both links are log-concave: h′ < 0).
    fn hazard(&self, z: f64) -> (f64, f64) {
        match self {
            Link::Logit => (self.cdf(-z), -self.pdf(z)),
            Link::Probit => {
                let h = dist::inv_mills(z);
                (h, -h * (z + h))
            }
        }
    }

    /// One binary observation's ln-likelihood ln F(±η) and its first two
    /// derivatives in η (+ for a hit, − for a miss: 1 − F(η) = F(−η)).
    fn obs(&self, eta: f64, hit: bool) -> (f64, f64, f64) {
        let s = if hit { 1.0 } else { -1.0 };
        let (h, dh) = self.hazard(s * eta);
        (self.ln_cdf(s * eta), s * h, dh)
    }
}

/// ln(1 + eˣ) without overflow.
fn softplus(x: f64) -> f64 {
    x.max(0.0) + (-x.abs()).exp().ln_1p()
}

/// ln √(2π).
const LN_SQRT_2PI: f64 = 0.918_938_533_204_672_8;

/// The â-vs-a fit: ln â = β₀ + β₁·ln a + ε, ε ~ N(0, τ²), by maximum
/// likelihood with responses at or below the floor left-censored.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AhatFit {
    pub beta0: f64,
    pub beta1: f64,
    /// The residual standard deviation's MLE (RSS/n without censoring).
    pub tau: f64,
    /// Covariance of (β₀, β₁, τ): the inverse observed information.
    pub cov: [[f64; 3]; 3],
    /// Points, censored ones included.
    pub n: usize,
    /// Points at or below the floor.
    pub censored: usize,
    /// The maximised log-likelihood (densities of ln â, probabilities of the
    /// censored).
    pub loglik: f64,
    /// Newton iterations taken.
    pub iterations: usize,
}

/// The â-vs-a regression (MIL-HDBK-1823A's â vs a analysis): ln â on ln a by
/// maximum likelihood, responses with ln â ≤ `ln_floor` left-censored there
/// (the Tobit likelihood: uncensored terms ln φ((y − xβ)/τ) − ln τ, censored
/// ones ln Φ((c − xβ)/τ)). Without censored points the MLE is ordinary least
/// squares with τ̂² = RSS/n (the MLE's, not OLS's unbiased RSS/(n − 2)).
///
/// Damped Newton on (β₀, β₁, ln τ) from the least-squares start, analytic
/// gradient and Hessian; the covariance is the inverse observed information
/// at the optimum, mapped to τ (for no censoring exactly τ̂²(XᵀX)⁻¹ for β,
/// τ̂²/(2n) for τ, and 0 between them). β₁ ≤ 0 is an error: no POD.
pub fn ahat_fit(ln_a: &[f64], ln_ahat: &[f64], ln_floor: Option<f64>) -> Result<AhatFit, FitError> {
    check_sizes(ln_a, ln_ahat.len(), 3)?;
    let censored = censoring(ln_ahat, ln_floor)?;
    let floor = ln_floor.unwrap_or(f64::NEG_INFINITY);
    let y: Vec<f64> = ln_ahat.iter().map(|&v| v.max(floor)).collect();
    let (b0, b1, rss) = ols(ln_a, &y);
    if rss <= 0.0 {
        return Err(FitError::PerfectFit);
    }
    let tobit = Tobit {
        x: ln_a,
        y: &y,
        censored: &censored,
        floor,
    };
    let start = Vector3::new(b0, b1, 0.5 * (rss / ln_a.len() as f64).ln());
    let (theta, loglik, info, iterations) = newton_max(|t| tobit.eval(t), start)?;
    if theta[1] <= 0.0 {
        return Err(FitError::NonPositiveSlope { beta1: theta[1] });
    }
    let inv = info.try_inverse().ok_or(FitError::SingularInformation)?;
    let tau = theta[2].exp();
    // (β₀, β₁, ln τ) → (β₀, β₁, τ): the Jacobian diag(1, 1, τ).
    let jac = [1.0, 1.0, tau];
    Ok(AhatFit {
        beta0: theta[0],
        beta1: theta[1],
        tau,
        cov: std::array::from_fn(|i| std::array::from_fn(|j| inv[(i, j)] * jac[i] * jac[j])),
        n: ln_a.len(),
        censored: censored.iter().filter(|&&c| c).count(),
        loglik,
        iterations,
    })
}

/// Which responses are censored (ln â ≤ floor); the floor and every
/// uncensored response must be finite, and not all may be censored.
fn censoring(ln_ahat: &[f64], ln_floor: Option<f64>) -> Result<Vec<bool>, FitError> {
    if ln_floor.is_some_and(|c| !c.is_finite()) {
        return Err(FitError::NonFinite);
    }
    let censored: Vec<bool> = ln_ahat
        .iter()
        .map(|&y| ln_floor.is_some_and(|c| y <= c))
        .collect();
    if ln_ahat
        .iter()
        .zip(&censored)
        .any(|(y, &c)| !c && !y.is_finite())
    {
        return Err(FitError::NonFinite);
    }
    if censored.iter().all(|&c| c) {
        return Err(FitError::AllCensored);
    }
    Ok(censored)
}

/// Lengths, count, finiteness and spread of the sizes.
fn check_sizes(ln_a: &[f64], responses: usize, need: usize) -> Result<(), FitError> {
    if ln_a.len() != responses {
        return Err(FitError::LengthMismatch {
            a: ln_a.len(),
            responses,
        });
    }
    if ln_a.len() < need {
        return Err(FitError::TooFewPoints {
            got: ln_a.len(),
            need,
        });
    }
    if ln_a.iter().any(|x| !x.is_finite()) {
        return Err(FitError::NonFinite);
    }
    if ln_a.iter().all(|&x| x == ln_a[0]) {
        return Err(FitError::NoSpread);
    }
    Ok(())
}

/// Least squares y = b₀ + b₁x: (b₀, b₁, RSS), on centred x.
fn ols(x: &[f64], y: &[f64]) -> (f64, f64, f64) {
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxx: f64 = x.iter().map(|xi| (xi - mx).powi(2)).sum();
    let sxy: f64 = x.iter().zip(y).map(|(xi, yi)| (xi - mx) * (yi - my)).sum();
    let b1 = sxy / sxx;
    let b0 = my - b1 * mx;
    let rss = x
        .iter()
        .zip(y)
        .map(|(xi, yi)| (yi - b0 - b1 * xi).powi(2))
        .sum();
    (b0, b1, rss)
}

/// The censored-normal (Tobit) log-likelihood of ln â in θ = (β₀, β₁, ln τ).
struct Tobit<'a> {
    x: &'a [f64],
    y: &'a [f64],
    censored: &'a [bool],
    floor: f64,
}

impl Tobit<'_> {
    /// ℓ(θ), its gradient and its Hessian.
    fn eval(&self, theta: &Vector3<f64>) -> (f64, Vector3<f64>, Matrix3<f64>) {
        let (s, tau) = (theta[2], theta[2].exp());
        let (mut l, mut g, mut h) = (0.0, Vector3::zeros(), Matrix3::zeros());
        for ((&x, &y), &cens) in self.x.iter().zip(self.y).zip(self.censored) {
            let m = theta[0] + theta[1] * x;
            let t = if cens {
                censored_term((self.floor - m) / tau, tau)
            } else {
                observed_term((y - m) / tau, tau, s)
            };
            l += t.l;
            g += Vector3::new(t.gb, t.gb * x, t.gs);
            let hb = Vector3::new(t.hbs, t.hbs * x, t.hss);
            let xx = [1.0, x];
            for i in 0..2 {
                for j in 0..2 {
                    h[(i, j)] += t.hbb * xx[i] * xx[j];
                }
                h[(i, 2)] += hb[i];
                h[(2, i)] += hb[i];
            }
            h[(2, 2)] += hb[2];
        }
        (l, g, h)
    }
}

/// One point's share of the Tobit ℓ: its value, the gradient's β and ln τ
/// coefficients (∂ℓ/∂β = gb·x), and the Hessian's (ββ: hbb·xxᵀ, β ln τ:
/// hbs·x, ln τ ln τ: hss).
struct Term {
    l: f64,
    gb: f64,
    gs: f64,
    hbb: f64,
    hbs: f64,
    hss: f64,
}

/// An observed point: ln φ(z) − ln τ at z = (y − xβ)/τ.
fn observed_term(z: f64, tau: f64, ln_tau: f64) -> Term {
    Term {
        l: -LN_SQRT_2PI - 0.5 * z * z - ln_tau,
        gb: z / tau,
        gs: z * z - 1.0,
        hbb: -1.0 / (tau * tau),
        hbs: -2.0 * z / tau,
        hss: -2.0 * z * z,
    }
}

/// A censored point: ln Φ(w) at w = (c − xβ)/τ, with λ = φ(w)/Φ(w) and
/// κ = λ(w + λ) = −λ′.
fn censored_term(w: f64, tau: f64) -> Term {
    let lam = dist::inv_mills(w);
    let kap = lam * (w + lam);
    Term {
        l: dist::ln_cdf(w),
        gb: -lam / tau,
        gs: -lam * w,
        hbb: -kap / (tau * tau),
        hbs: (lam - kap * w) / tau,
        hss: w * (lam - kap * w),
    }
}

/// At most this many Newton tries (accepted or not).
const NEWTON_MAX: usize = 200;

/// Maximises f (value, gradient, Hessian) by Newton steps, damped
/// (Levenberg: −H + λ·I) where −H is not positive definite or the step would
/// lower f. Once the Newton decrement gᵀ(−H)⁻¹g (twice the gain the quadratic
/// model promises) is at f's rounding level, full steps are taken unchecked
/// (f can no longer resolve them) until one is below 1e-12 relative.
/// Returns θ̂, f(θ̂), the observed information −H(θ̂) and the tries taken.
fn newton_max(
    f: impl Fn(&Vector3<f64>) -> (f64, Vector3<f64>, Matrix3<f64>),
    start: Vector3<f64>,
) -> Result<(Vector3<f64>, f64, Matrix3<f64>, usize), FitError> {
    let mut theta = start;
    let (mut l, mut g, mut h) = f(&theta);
    let mut lambda = 0.0;
    for it in 1..=NEWTON_MAX {
        if let Some(step) = (-h).cholesky().map(|c| c.solve(&g)) {
            if g.dot(&step) <= 1e-12 * (1.0 + l.abs()) {
                theta += step;
                (l, g, h) = f(&theta);
                if (0..3).all(|i| step[i].abs() <= 1e-12 * (1.0 + theta[i].abs())) {
                    return Ok((theta, l, -h, it));
                }
                continue;
            }
        }
        match damped_step(&h, &g, lambda).map(|step| (step, f(&(theta + step)))) {
            Some((step, (l2, g2, h2))) if l2.is_finite() && l2 >= l => {
                (theta, l, g, h) = (theta + step, l2, g2, h2);
                lambda = if lambda > 1e-6 { lambda / 10.0 } else { 0.0 };
            }
            _ => lambda = (lambda * 10.0).max(1e-6),
        }
        if lambda > 1e20 {
            break;
        }
    }
    Err(FitError::NotConverged {
        iterations: NEWTON_MAX,
    })
}

/// The Levenberg step (−H + λ·max|Hᵢᵢ|·I)⁻¹g, if that matrix is positive
/// definite.
fn damped_step(h: &Matrix3<f64>, g: &Vector3<f64>, lambda: f64) -> Option<Vector3<f64>> {
    let scale = (0..3).map(|i| h[(i, i)].abs()).fold(1e-300, f64::max);
    let a = -h + Matrix3::identity() * (lambda * scale);
    a.cholesky().map(|c| c.solve(g))
}

/// A POD curve POD(a) = F((ln a − μ)/σ) with the covariance of (μ, σ), from
/// either fit: a_p, its Wald bound and the curve's lower bound by the delta
/// method (MIL-HDBK-1823A's a90/95).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PodCurve {
    pub mu: f64,
    pub sigma: f64,
    /// Covariance of (μ, σ).
    pub cov: [[f64; 2]; 2],
    /// F: [`Link::Probit`] (Φ) for â vs a.
    pub link: Link,
}

impl PodCurve {
    /// POD at ln a.
    pub fn pod(&self, ln_a: f64) -> f64 {
        self.link.cdf((ln_a - self.mu) / self.sigma)
    }

    /// ln a_p = μ + F⁻¹(p)·σ: the size detected with probability p.
    pub fn ln_a_p(&self, p: f64) -> f64 {
        self.mu + self.link.quantile(p) * self.sigma
    }

    /// The one-sided `conf` upper Wald bound on ln a_p: ln a_p + z_conf·se,
    /// se² = var μ + z_p² var σ + 2 z_p cov(μ, σ), z_p = F⁻¹(p), z_conf =
    /// Φ⁻¹(conf); a90/95 = exp(ln_a_p_upper(0.9, 0.95)).
    pub fn ln_a_p_upper(&self, p: f64, conf: f64) -> f64 {
        let zp = self.link.quantile(p);
        let [[vm, c], [_, vs]] = self.cov;
        let se = (vm + zp * zp * vs + 2.0 * zp * c).max(0.0).sqrt();
        self.ln_a_p(p) + dist::quantile(conf) * se
    }

    /// The one-sided `conf` lower bound of the POD curve at ln a:
    /// F(ẑ − z_conf·se(ẑ)), ẑ = (ln a − μ)/σ, var ẑ = (var μ + ẑ² var σ +
    /// 2ẑ cov(μ, σ))/σ² by the delta method.
    pub fn pod_lower(&self, ln_a: f64, conf: f64) -> f64 {
        let z = (ln_a - self.mu) / self.sigma;
        let [[vm, c], [_, vs]] = self.cov;
        let se = ((vm + z * z * vs + 2.0 * z * c).max(0.0)).sqrt() / self.sigma;
        self.link.cdf(z - dist::quantile(conf) * se)
    }
}

/// The POD curve of an â-vs-a fit at the decision threshold ln â_dec: a is
/// detected when â > â_dec, so POD(a) = Φ((ln a − μ)/σ) with μ = (ln â_dec −
/// β₀)/β₁, σ = τ/β₁, and cov(μ, σ) = J Σ Jᵀ by the delta method (MIL-HDBK-1823A
/// â vs a), J = ∂(μ, σ)/∂(β₀, β₁, τ).
pub fn ahat_pod(fit: &AhatFit, ln_ahat_dec: f64) -> PodCurve {
    let b1 = fit.beta1;
    let mu = (ln_ahat_dec - fit.beta0) / b1;
    let sigma = fit.tau / b1;
    let jac = [[-1.0 / b1, -mu / b1, 0.0], [0.0, -sigma / b1, 1.0 / b1]];
    PodCurve {
        mu,
        sigma,
        cov: sandwich(&jac, &fit.cov),
        link: Link::Probit,
    }
}

/// J Σ Jᵀ for a 2×N Jacobian.
fn sandwich<const N: usize>(j: &[[f64; N]; 2], s: &[[f64; N]; N]) -> [[f64; 2]; 2] {
    std::array::from_fn(|a| {
        std::array::from_fn(|b| {
            (0..N)
                .flat_map(|k| (0..N).map(move |l| (k, l)))
                .map(|(k, l)| j[a][k] * s[k][l] * j[b][l])
                .sum()
        })
    })
}

/// The hit/miss fit: P(hit | a) = F(b₀ + b₁·ln a).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GlmFit {
    pub link: Link,
    pub b0: f64,
    pub b1: f64,
    /// Covariance of (b₀, b₁): (XᵀWX)⁻¹, the expected information's inverse.
    pub cov: [[f64; 2]; 2],
    pub loglik: f64,
    /// −2·loglik (the saturated binary model's log-likelihood is 0).
    pub deviance: f64,
    pub n: usize,
    pub hits: usize,
    /// IRLS iterations taken.
    pub iterations: usize,
}

/// At most this many IRLS iterations (statsmodels' default).
const IRLS_MAX: usize = 100;

/// The hit/miss GLM (MIL-HDBK-1823A's hit/miss analysis): P(hit) = F(b₀ +
/// b₁·ln a), fitted by IRLS (Fisher scoring) as statsmodels' GLM(Binomial)
/// does — start μ = (y + ½)/2, stop when the deviance changes by at most
/// 1e-12 relative — so coefficients agree with it to ~1e-8. The covariance
/// is (XᵀWX)⁻¹ with W = f(η)²/(μ(1 − μ)) at the optimum (expected information,
/// what statsmodels reports; for the logit it is also the observed).
/// Separation (no overlap of hits and misses, or one class empty) is an error.
pub fn glm_hitmiss(ln_a: &[f64], hit: &[bool], link: Link) -> Result<GlmFit, FitError> {
    check_sizes(ln_a, hit.len(), 2)?;
    check_overlap(ln_a, hit)?;
    let eta0 = |h: bool| link.quantile(if h { 0.75 } else { 0.25 });
    let mut eta: Vec<f64> = hit.iter().map(|&h| eta0(h)).collect();
    let mut dev = deviance(link, &eta, hit);
    for it in 1..=IRLS_MAX {
        let (b0, b1) = irls_step(link, ln_a, hit, &eta)?;
        eta = ln_a.iter().map(|x| b0 + b1 * x).collect();
        let new = deviance(link, &eta, hit);
        if !new.is_finite() {
            return Err(FitError::Separated);
        }
        if (new - dev).abs() <= 1e-12 * dev.abs() {
            return glm_result(link, ln_a, hit, (b0, b1), it);
        }
        dev = new;
    }
    Err(FitError::NotConverged {
        iterations: IRLS_MAX,
    })
}

/// Some hit above some miss and some miss above some hit, strictly: else
/// (complete or quasi-complete separation) the likelihood climbs forever.
fn check_overlap(ln_a: &[f64], hit: &[bool]) -> Result<(), FitError> {
    let range = |want: bool| {
        let xs = ln_a
            .iter()
            .zip(hit)
            .filter(|(_, &h)| h == want)
            .map(|(x, _)| *x);
        xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
            (lo.min(x), hi.max(x))
        })
    };
    let ((hit_lo, hit_hi), (miss_lo, miss_hi)) = (range(true), range(false));
    if miss_hi > hit_lo && hit_hi > miss_lo {
        Ok(())
    } else {
        Err(FitError::Separated)
    }
}

/// −2 Σ ln F(±η).
fn deviance(link: Link, eta: &[f64], hit: &[bool]) -> f64 {
    -2.0 * eta
        .iter()
        .zip(hit)
        .map(|(&e, &h)| link.obs(e, h).0)
        .sum::<f64>()
}

/// IRLS weights at η: f²/(F(η)F(−η)) and the working response
/// η + (y − μ)/f (1 − F(η) as F(−η), so the tails keep their digits).
fn irls_terms(link: Link, eta: f64, hit: bool) -> (f64, f64) {
    let (mu, nu, f) = (link.cdf(eta), link.cdf(-eta), link.pdf(eta));
    let resid = if hit { nu } else { -mu };
    (f * f / (mu * nu), eta + resid / f)
}

/// Σ w·(1, x)(1, x)ᵀ over the points, as (Σw, Σwx, Σwx²).
fn weighted_moments(ws: impl Iterator<Item = (f64, f64)>) -> [f64; 3] {
    ws.fold([0.0; 3], |[s0, s1, s2], (w, x)| {
        [s0 + w, s1 + w * x, s2 + w * x * x]
    })
}

/// One weighted least-squares step: solves XᵀWX b = XᵀWz.
fn irls_step(link: Link, ln_a: &[f64], hit: &[bool], eta: &[f64]) -> Result<(f64, f64), FitError> {
    let terms: Vec<(f64, f64)> = eta
        .iter()
        .zip(hit)
        .map(|(&e, &h)| irls_terms(link, e, h))
        .collect();
    let [s0, s1, s2] = weighted_moments(terms.iter().zip(ln_a).map(|(&(w, _), &x)| (w, x)));
    let (r0, r1) = terms
        .iter()
        .zip(ln_a)
        .fold((0.0, 0.0), |(r0, r1), (&(w, z), &x)| {
            (r0 + w * z, r1 + w * z * x)
        });
    let det = s0 * s2 - s1 * s1;
    let b = ((s2 * r0 - s1 * r1) / det, (s0 * r1 - s1 * r0) / det);
    if det > 0.0 && b.0.is_finite() && b.1.is_finite() {
        Ok(b)
    } else {
        Err(FitError::Separated)
    }
}

/// The fit at (b₀, b₁): (XᵀWX)⁻¹ there, log-likelihood and deviance.
fn glm_result(
    link: Link,
    ln_a: &[f64],
    hit: &[bool],
    (b0, b1): (f64, f64),
    iterations: usize,
) -> Result<GlmFit, FitError> {
    let eta: Vec<f64> = ln_a.iter().map(|x| b0 + b1 * x).collect();
    let w = eta.iter().zip(hit).map(|(&e, &h)| irls_terms(link, e, h).0);
    let [s0, s1, s2] = weighted_moments(w.zip(ln_a.iter().copied()));
    let det = s0 * s2 - s1 * s1;
    if !(det > 0.0 && det.is_finite()) {
        return Err(FitError::SingularInformation);
    }
    let deviance = deviance(link, &eta, hit);
    Ok(GlmFit {
        link,
        b0,
        b1,
        cov: [[s2 / det, -s1 / det], [-s1 / det, s0 / det]],
        loglik: -0.5 * deviance,
        deviance,
        n: ln_a.len(),
        hits: hit.iter().filter(|&&h| h).count(),
        iterations,
    })
}

impl GlmFit {
    /// The POD curve F((ln a − μ)/σ) with μ = −b₀/b₁, σ = 1/b₁ and cov(μ, σ)
    /// by the delta method, J = ∂(μ, σ)/∂(b₀, b₁) = [[−σ, −μσ], [0, −σ²]];
    /// b₁ ≤ 0 is an error (POD must grow with size).
    pub fn to_curve(&self) -> Result<PodCurve, FitError> {
        if self.b1 <= 0.0 {
            return Err(FitError::NonPositiveSlope { beta1: self.b1 });
        }
        let sigma = 1.0 / self.b1;
        let mu = -self.b0 * sigma;
        let jac = [[-sigma, -mu * sigma], [0.0, -sigma * sigma]];
        Ok(PodCurve {
            mu,
            sigma,
            cov: sandwich(&jac, &self.cov),
            link: self.link,
        })
    }
}

/// The profile log-likelihood of x_p = ln a_p: with b₀ = F⁻¹(p) − b₁·x_p,
/// η = z_p + b₁(ln a − x_p), the maximum over b₁ > 0. ℓ is concave in b₁
/// (both links are log-concave), so the root of ℓ′ is bracketed by doubling
/// from `b_start` and found by safeguarded Newton; if ℓ falls from b₁ = 0 on,
/// the supremum is ℓ there (a flat curve at p).
fn profile_loglik(link: Link, ln_a: &[f64], hit: &[bool], zp: f64, xp: f64, b_start: f64) -> f64 {
    let eval = |b: f64| {
        ln_a.iter()
            .zip(hit)
            .fold((0.0, 0.0, 0.0), |(l, g, h), (&x, &y)| {
                let u = x - xp;
                let (lo, d1, d2) = link.obs(zp + b * u, y);
                (l + lo, g + d1 * u, h + d2 * u * u)
            })
    };
    let (l0, g0, _) = eval(0.0);
    if g0 <= 0.0 {
        return l0;
    }
    let (mut lo, mut hi) = (0.0, b_start);
    while eval(hi).1 > 0.0 && hi < 1e300 {
        (lo, hi) = (hi, 2.0 * hi);
    }
    eval(concave_argmax(eval, lo, hi)).0
}

/// The maximiser of a concave ℓ in [lo, hi] with ℓ′(lo) > 0 ≥ ℓ′(hi)
/// (`eval` gives ℓ, ℓ′, ℓ″): Newton steps kept inside the shrinking bracket,
/// bisection where one would leave it, to 1e-14 relative.
fn concave_argmax(eval: impl Fn(f64) -> (f64, f64, f64), mut lo: f64, mut hi: f64) -> f64 {
    let mut b = 0.5 * (lo + hi);
    for _ in 0..200 {
        let (_, g, h) = eval(b);
        if g > 0.0 {
            lo = b
        } else {
            hi = b
        }
        let newton = b - g / h;
        let next = if newton > lo && newton < hi {
            newton
        } else {
            0.5 * (lo + hi)
        };
        let done = (next - b).abs() <= 1e-14 * b || hi - lo <= 1e-14 * hi;
        b = next;
        if done {
            break;
        }
    }
    b
}

/// The one-sided `conf` likelihood-ratio upper bound on ln a_p for hit/miss
/// data (the bound MIL-HDBK-1823A recommends for hit/miss a90/95): the
/// largest x_p above ln â_p with profile deviance 2(ℓ̂ − ℓ_profile(x_p)) equal
/// to the χ²₁ quantile at 2·conf − 1 (one-sided 95 % ↔ two-sided 90 %,
/// 2.7055). The deviance's sublevel sets are intervals (ℓ is concave in
/// (b₀, b₁), and x_p = (z_p − b₀)/b₁ maps its convex superlevel sets in
/// b₁ > 0 onto intervals), so the first crossing is the largest. Bracketed by
/// steps doubling from σ̂/4, then bisected to 1e-12. `Unbounded` if the
/// deviance stays under the cut up to max ln a + 10σ̂ (asymptotically: the
/// slope's own LR test is not significant at that level).
pub fn lr_upper_ln_a_p(
    ln_a: &[f64],
    hit: &[bool],
    link: Link,
    fit: &GlmFit,
    p: f64,
    conf: f64,
) -> Result<f64, FitError> {
    check_lr_inputs(ln_a, hit, link, fit, p, conf)?;
    let zp = link.quantile(p);
    let x_hat = (zp - fit.b0) / fit.b1;
    let sigma = 1.0 / fit.b1;
    let cut = dist::chi2_1_quantile(2.0 * conf - 1.0);
    let dev = |xp: f64| 2.0 * (fit.loglik - profile_loglik(link, ln_a, hit, zp, xp, fit.b1));
    let limit = ln_a.iter().copied().fold(f64::NEG_INFINITY, f64::max) + 10.0 * sigma;
    if x_hat >= limit {
        return Err(FitError::Unbounded);
    }
    let (mut lo, mut step) = (x_hat, 0.25 * sigma);
    let mut hi = (lo + step).min(limit);
    while dev(hi) <= cut {
        if hi >= limit {
            return Err(FitError::Unbounded);
        }
        step *= 2.0;
        (lo, hi) = (hi, (hi + step).min(limit));
    }
    while hi - lo > 1e-12 * (1.0 + hi.abs()) {
        let mid = 0.5 * (lo + hi);
        if dev(mid) > cut {
            hi = mid
        } else {
            lo = mid
        }
    }
    Ok(0.5 * (lo + hi))
}

/// The inputs of [`lr_upper_ln_a_p`]: the fit must be this link's fit of
/// these data, with b₁ > 0; p in (0, 1) and conf in (½, 1).
fn check_lr_inputs(
    ln_a: &[f64],
    hit: &[bool],
    link: Link,
    fit: &GlmFit,
    p: f64,
    conf: f64,
) -> Result<(), FitError> {
    check_sizes(ln_a, hit.len(), 2)?;
    let hits = hit.iter().filter(|&&h| h).count();
    if fit.link != link || fit.n != ln_a.len() || fit.hits != hits {
        return Err(FitError::FitMismatch);
    }
    if fit.b1 <= 0.0 {
        return Err(FitError::NonPositiveSlope { beta1: fit.b1 });
    }
    if !(p > 0.0 && p < 1.0) {
        return Err(FitError::BadProbability { value: p });
    }
    if !(conf > 0.5 && conf < 1.0) {
        return Err(FitError::BadProbability { value: conf });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::jobs::normal_pair;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Test-side links, written apart from [`Link`]: the logistic and Φ.
    fn logistic(z: f64) -> f64 {
        1.0 / (1.0 + (-z).exp())
    }
    fn phi_cdf(z: f64) -> f64 {
        0.5 * libm::erfc(-z / std::f64::consts::SQRT_2)
    }
    fn phi_pdf(z: f64) -> f64 {
        (-0.5 * z * z).exp() / (2.0 * std::f64::consts::PI).sqrt()
    }
    fn test_cdf(link: Link, z: f64) -> f64 {
        match link {
            Link::Logit => logistic(z),
            Link::Probit => phi_cdf(z),
        }
    }

    /// `n` sizes uniform in [lo, hi] and `n` standard normals, seeded.
    fn draws(n: usize, lo: f64, hi: f64, seed: u64) -> (Vec<f64>, Vec<f64>) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let x: Vec<f64> = (0..n)
            .map(|_| lo + (hi - lo) * rng.random::<f64>())
            .collect();
        let e: Vec<f64> = (0..n).map(|_| normal_pair(&mut rng).0).collect();
        (x, e)
    }

    /// â-vs-a data ln â = b0 + b1 ln a + τε.
    fn ahat_data(n: usize, (b0, b1, tau): (f64, f64, f64), seed: u64) -> (Vec<f64>, Vec<f64>) {
        let (x, e) = draws(n, -1.0, 2.0, seed);
        let y = x
            .iter()
            .zip(&e)
            .map(|(x, e)| b0 + b1 * x + tau * e)
            .collect();
        (x, y)
    }

    /// Hit/miss data with P(hit) = F(b0 + b1 ln a), F the test-side link.
    fn hitmiss_data(
        n: usize,
        link: Link,
        (b0, b1): (f64, f64),
        seed: u64,
    ) -> (Vec<f64>, Vec<bool>) {
        let (x, _) = draws(n, -1.0, 2.0, seed);
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5eed);
        let hit = x
            .iter()
            .map(|x| rng.random::<f64>() < test_cdf(link, b0 + b1 * x))
            .collect();
        (x, hit)
    }

    fn close(got: f64, want: f64, rel: f64) -> bool {
        (got - want).abs() <= rel * want.abs().max(1e-300)
    }

    /// The Tobit log-likelihood in (β₀, β₁, τ), written here from its
    /// definition.
    fn tobit_ll(x: &[f64], y: &[f64], floor: f64, th: [f64; 3]) -> f64 {
        let [b0, b1, tau] = th;
        x.iter()
            .zip(y)
            .map(|(x, &y)| {
                let m = b0 + b1 * x;
                if y <= floor {
                    phi_cdf((floor - m) / tau).ln()
                } else {
                    let z = (y - m) / tau;
                    -0.5 * (2.0 * std::f64::consts::PI).ln() - tau.ln() - 0.5 * z * z
                }
            })
            .sum()
    }

    /// Without censoring the fit is OLS in closed form, τ̂² = RSS/n, the
    /// log-likelihood −n/2·(ln 2π + 1) − n ln τ̂, and the covariance exactly
    /// τ̂²(XᵀX)⁻¹ for β, τ̂²/(2n) for τ and 0 between β and τ. A floor below
    /// every response changes nothing.
    #[test]
    fn uncensored_ahat_fit_is_ols_with_the_mle_variance() {
        let (x, y) = ahat_data(50, (0.5, 1.3, 0.3), 1);
        let fit = ahat_fit(&x, &y, None).unwrap();
        let n = x.len() as f64;
        let (sx, sy) = (x.iter().sum::<f64>(), y.iter().sum::<f64>());
        let sxx: f64 = x.iter().map(|x| x * x).sum();
        let sxy: f64 = x.iter().zip(&y).map(|(x, y)| x * y).sum();
        let det = n * sxx - sx * sx;
        let b1 = (n * sxy - sx * sy) / det;
        let b0 = (sy - b1 * sx) / n;
        let rss: f64 = x
            .iter()
            .zip(&y)
            .map(|(x, y)| (y - b0 - b1 * x).powi(2))
            .sum();
        let tau2 = rss / n;
        assert!(
            close(fit.beta0, b0, 1e-12) && close(fit.beta1, b1, 1e-12),
            "{fit:?}"
        );
        assert!(close(fit.tau * fit.tau, tau2, 1e-12), "{fit:?}");
        let ll = -0.5 * n * ((2.0 * std::f64::consts::PI).ln() + 1.0) - 0.5 * n * tau2.ln();
        assert!(close(fit.loglik, ll, 1e-13));
        let want = [
            [tau2 * sxx / det, -tau2 * sx / det, 0.0],
            [-tau2 * sx / det, tau2 * n / det, 0.0],
            [0.0, 0.0, tau2 / (2.0 * n)],
        ];
        for i in 0..3 {
            for j in 0..3 {
                let scale = (want[i][i] * want[j][j]).sqrt();
                assert!(
                    (fit.cov[i][j] - want[i][j]).abs() <= 1e-10 * scale,
                    "cov[{i}][{j}]"
                );
            }
        }
        assert_eq!((fit.n, fit.censored), (50, 0));
        let floored = ahat_fit(&x, &y, Some(-100.0)).unwrap();
        assert_eq!(floored, fit);
    }

    /// With about a third of the responses under the floor, the returned
    /// optimum is the Tobit likelihood's maximum, checked against the
    /// likelihood written in this test: equal log-likelihood (1e-9), a
    /// vanishing finite-difference gradient, lower values all around, and a
    /// covariance equal to the inverse of the finite-difference Hessian.
    #[test]
    fn censored_fit_is_the_tobit_maximum() {
        let (x, y) = ahat_data(200, (0.2, 1.1, 0.45), 2);
        let floor = 0.4;
        let fit = ahat_fit(&x, &y, Some(floor)).unwrap();
        let k = y.iter().filter(|&&v| v <= floor).count();
        assert!(fit.censored == k && k > 50 && k < 100, "{k} censored");
        let th = [fit.beta0, fit.beta1, fit.tau];
        let ll = |t: [f64; 3]| tobit_ll(&x, &y, floor, t);
        assert!(
            (fit.loglik - ll(th)).abs() < 1e-9,
            "{} vs {}",
            fit.loglik,
            ll(th)
        );
        let se: Vec<f64> = (0..3).map(|i| fit.cov[i][i].sqrt()).collect();
        let shift = |t: [f64; 3], i: usize, d: f64| {
            let mut t = t;
            t[i] += d;
            t
        };
        let mut hess = Matrix3::zeros();
        for i in 0..3 {
            let h = 1e-4 * se[i];
            let g = (ll(shift(th, i, h)) - ll(shift(th, i, -h))) / (2.0 * h);
            assert!((g * se[i]).abs() < 1e-5, "gradient {i}: {g}");
            for j in 0..3 {
                let (hi, hj) = (1e-3 * se[i], 1e-3 * se[j]);
                let f = |a: f64, b: f64| ll(shift(shift(th, i, a), j, b));
                hess[(i, j)] =
                    (f(hi, hj) - f(hi, -hj) - f(-hi, hj) + f(-hi, -hj)) / (4.0 * hi * hj);
            }
        }
        let cov = (-hess).try_inverse().unwrap();
        for i in 0..3 {
            for j in 0..3 {
                let d = (cov[(i, j)] - fit.cov[i][j]).abs() / (se[i] * se[j]);
                assert!(
                    d < 1e-4,
                    "cov[{i}][{j}] {} vs {}",
                    fit.cov[i][j],
                    cov[(i, j)]
                );
            }
        }
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for _ in 0..50 {
            let t: [f64; 3] =
                std::array::from_fn(|i| th[i] + 0.05 * se[i] * normal_pair(&mut rng).0);
            assert!(ll(t) < fit.loglik);
        }
        // The censored points matter: ignoring them (OLS on the floored
        // values) gives another answer.
        let ols = ahat_fit(
            &x,
            &y.iter().map(|v| v.max(floor)).collect::<Vec<_>>(),
            None,
        )
        .unwrap();
        assert!((ols.beta1 - fit.beta1).abs() > 3.0 * se[1], "{ols:?}");
    }

    /// Fits of synthetic data recover the parameters within 4 standard
    /// errors, with and without censoring.
    #[test]
    fn ahat_fit_recovers_the_parameters() {
        let truth = (0.3, 1.4, 0.35);
        for (seed, floor) in [(4, None), (5, Some(0.5)), (6, Some(1.2))] {
            let (x, y) = ahat_data(400, truth, seed);
            let fit = ahat_fit(&x, &y, floor).unwrap();
            let est = [fit.beta0, fit.beta1, fit.tau];
            for (i, t) in [truth.0, truth.1, truth.2].into_iter().enumerate() {
                let z = (est[i] - t) / fit.cov[i][i].sqrt();
                assert!(z.abs() < 4.0, "seed {seed} param {i}: z {z} ({fit:?})");
            }
            assert!(fit.iterations < 30, "{fit:?}");
        }
    }

    /// Every input error of the â-vs-a fit.
    #[test]
    fn ahat_fit_errors() {
        let x = [0.0, 1.0, 2.0, 3.0];
        let y = [0.1, 0.9, 2.2, 2.9];
        assert_eq!(
            ahat_fit(&x[..2], &y[..2], None),
            Err(FitError::TooFewPoints { got: 2, need: 3 })
        );
        assert_eq!(
            ahat_fit(&x, &y[..3], None),
            Err(FitError::LengthMismatch { a: 4, responses: 3 })
        );
        assert_eq!(ahat_fit(&[1.0; 4], &y, None), Err(FitError::NoSpread));
        assert_eq!(
            ahat_fit(&x, &[0.1, f64::NAN, 2.0, 3.0], None),
            Err(FitError::NonFinite)
        );
        assert_eq!(ahat_fit(&x, &y, Some(f64::NAN)), Err(FitError::NonFinite));
        assert_eq!(
            ahat_fit(&x, &[0.0, 1.0, 2.0, 3.0], None),
            Err(FitError::PerfectFit)
        );
        assert_eq!(ahat_fit(&x, &y, Some(5.0)), Err(FitError::AllCensored));
        match ahat_fit(&x, &[3.0, 2.2, 0.9, 0.1], None) {
            Err(FitError::NonPositiveSlope { beta1 }) => assert!(beta1 < 0.0),
            other => panic!("{other:?}"),
        }
        // ln 0 = −∞ under the floor is a censored point, not an error.
        let fit = ahat_fit(&x, &[f64::NEG_INFINITY, 0.9, 2.2, 2.9], Some(0.0)).unwrap();
        assert_eq!(fit.censored, 1);
    }

    /// An â-vs-a fit with a full covariance (all correlations non-zero, so
    /// every Jacobian entry shows).
    fn correlated_fit() -> AhatFit {
        AhatFit {
            beta0: 0.4,
            beta1: 1.3,
            tau: 0.5,
            cov: [
                [0.010, -0.004, 0.0015],
                [-0.004, 0.006, -0.001],
                [0.0015, -0.001, 0.002],
            ],
            n: 100,
            censored: 10,
            loglik: 0.0,
            iterations: 0,
        }
    }

    /// ∇f·Σ·∇g by central differences of f, g over (β₀, β₁, τ).
    fn fd_cov(fit: &AhatFit, f: impl Fn(&AhatFit) -> f64, g: impl Fn(&AhatFit) -> f64) -> f64 {
        let grad = |f: &dyn Fn(&AhatFit) -> f64| -> [f64; 3] {
            std::array::from_fn(|i| {
                let h = 1e-6;
                let mut up = fit.clone();
                let mut dn = fit.clone();
                let (u, d) = match i {
                    0 => (&mut up.beta0, &mut dn.beta0),
                    1 => (&mut up.beta1, &mut dn.beta1),
                    _ => (&mut up.tau, &mut dn.tau),
                };
                *u += h;
                *d -= h;
                (f(&up) - f(&dn)) / (2.0 * h)
            })
        };
        let (a, b) = (grad(&f), grad(&g));
        (0..3)
            .flat_map(|i| (0..3).map(move |j| (i, j)))
            .map(|(i, j)| a[i] * fit.cov[i][j] * b[j])
            .sum()
    }

    /// The delta-method covariance of (μ, σ) equals ∇Σ∇ᵀ with the gradients
    /// of μ and σ taken by finite differences of the point estimates (not of
    /// J), and the a90/95 and the POD lower bound equal the same
    /// finite-difference variance of ln a₉₀ = (ln â_dec − β₀ + z₀.₉ τ)/β₁ and
    /// of ẑ written here.
    #[test]
    fn ahat_pod_delta_method_matches_finite_differences() {
        let fit = correlated_fit();
        let dec = 1.1;
        let c = ahat_pod(&fit, dec);
        let mu = |f: &AhatFit| ahat_pod(f, dec).mu;
        let sigma = |f: &AhatFit| ahat_pod(f, dec).sigma;
        let want = [
            [fd_cov(&fit, mu, mu), fd_cov(&fit, mu, sigma)],
            [fd_cov(&fit, sigma, mu), fd_cov(&fit, sigma, sigma)],
        ];
        for (i, j) in [(0, 0), (0, 1), (1, 0), (1, 1)] {
            let (got, want) = (c.cov[i][j], want[i][j]);
            assert!((got - want).abs() < 1e-9, "cov[{i}][{j}] {got} vs {want}");
        }
        assert!(close(c.mu, (dec - 0.4) / 1.3, 1e-15) && close(c.sigma, 0.5 / 1.3, 1e-15));
        assert_eq!(c.link, Link::Probit);
        let z90 = 1.2815515655446004;
        let a90 = |f: &AhatFit| (dec - f.beta0 + z90 * f.tau) / f.beta1;
        assert!(close(c.ln_a_p(0.9), a90(&fit), 1e-14));
        let upper = a90(&fit) + 1.6448536269514727 * fd_cov(&fit, a90, a90).sqrt();
        assert!(
            (c.ln_a_p_upper(0.9, 0.95) - upper).abs() < 1e-8,
            "{} vs {upper}",
            c.ln_a_p_upper(0.9, 0.95)
        );
        for ln_a in [-0.5, 0.5, 1.0, 2.0] {
            let z = |f: &AhatFit| (ln_a - ahat_pod(f, dec).mu) / ahat_pod(f, dec).sigma;
            let lower = phi_cdf(z(&fit) - 1.6448536269514727 * fd_cov(&fit, z, z).sqrt());
            assert!(
                (c.pod_lower(ln_a, 0.95) - lower).abs() < 1e-8,
                "ln a {ln_a}"
            );
            assert!(c.pod_lower(ln_a, 0.95) < c.pod(ln_a));
            assert!(close(c.pod(ln_a), phi_cdf(z(&fit)), 1e-14));
        }
    }

    /// Coverage: over 400 seeded censored data sets (n = 60) the one-sided
    /// 95 % a90 bound lies above the true a90 in 91–98 % of them.
    #[test]
    fn ahat_a90_95_covers_the_true_a90() {
        let (b0, b1, tau, dec) = (0.2, 1.2, 0.4, 1.0);
        let truth = (dec - b0 + 1.2815515655446004 * tau) / b1;
        let covered = (0..400)
            .filter(|&seed| {
                let (x, y) = ahat_data(60, (b0, b1, tau), 1000 + seed);
                let fit = ahat_fit(&x, &y, Some(0.0)).unwrap();
                ahat_pod(&fit, dec).ln_a_p_upper(0.9, 0.95) > truth
            })
            .count();
        assert!((364..=392).contains(&covered), "{covered}/400");
    }

    /// Two dose groups: the fit is saturated, so F(b₀ + b₁xⱼ) = kⱼ/nⱼ exactly,
    /// b₁ = (F⁻¹(p₂) − F⁻¹(p₁))/(x₂ − x₁), and var ηⱼ = 1/(nⱼwⱼ) with
    /// wⱼ = f(ηⱼ)²/(pⱼ(1 − pⱼ)) (p(1 − p) for the logit), from which the
    /// covariance of (b₀, b₁) follows in closed form; test-side links.
    #[test]
    fn glm_two_dose_groups_match_the_closed_form() {
        let (x1, x2, n1, k1, n2, k2) = (0.2, 1.5, 20, 6, 25, 19);
        let mut x = vec![x1; n1];
        x.extend(vec![x2; n2]);
        let hit: Vec<bool> = (0..n1)
            .map(|i| i < k1)
            .chain((0..n2).map(|i| i < k2))
            .collect();
        let (p1, p2) = (k1 as f64 / n1 as f64, k2 as f64 / n2 as f64);
        for link in [Link::Logit, Link::Probit] {
            let fit = glm_hitmiss(&x, &hit, link).unwrap();
            let (eta, w): (Vec<f64>, Vec<f64>) = [p1, p2]
                .iter()
                .map(|&p| match link {
                    Link::Logit => ((p / (1.0 - p)).ln(), p * (1.0 - p)),
                    Link::Probit => {
                        let e = crate::study::dist::quantile(p);
                        (e, phi_pdf(e).powi(2) / (p * (1.0 - p)))
                    }
                })
                .unzip();
            let dx = x2 - x1;
            let b1 = (eta[1] - eta[0]) / dx;
            let b0 = eta[0] - b1 * x1;
            assert!(
                close(fit.b1, b1, 1e-10) && close(fit.b0, b0, 1e-9),
                "{link:?}: {fit:?} vs {b0} {b1}"
            );
            let (v1, v2) = (1.0 / (n1 as f64 * w[0]), 1.0 / (n2 as f64 * w[1]));
            let cov = [
                [
                    (x2 * x2 * v1 + x1 * x1 * v2) / (dx * dx),
                    -(x2 * v1 + x1 * v2) / (dx * dx),
                ],
                [-(x2 * v1 + x1 * v2) / (dx * dx), (v1 + v2) / (dx * dx)],
            ];
            for (i, j) in [(0, 0), (0, 1), (1, 1)] {
                assert!(
                    close(fit.cov[i][j], cov[i][j], 1e-9),
                    "{link:?} cov[{i}][{j}]"
                );
            }
            let ll =
                |k: usize, n: usize, p: f64| k as f64 * p.ln() + (n - k) as f64 * (1.0 - p).ln();
            assert!(close(fit.loglik, ll(k1, n1, p1) + ll(k2, n2, p2), 1e-12));
            assert!(close(fit.deviance, -2.0 * fit.loglik, 1e-15));
            assert_eq!((fit.n, fit.hits, fit.link), (45, 25, link));
        }
    }

    /// statsmodels 0.15 GLM(Binomial) on a fixed data set (x = −1 + 3i/59,
    /// the hit pattern below), fitted with tol = 1e-14: coefficients to 1e-8,
    /// covariance to 1e-7, log-likelihood to 1e-10, both links.
    #[test]
    fn glm_matches_statsmodels() {
        let pattern = "010000100101001011010110101101111011110111111101111111111111";
        let x: Vec<f64> = (0..60).map(|i| -1.0 + 3.0 * i as f64 / 59.0).collect();
        let hit: Vec<bool> = pattern.bytes().map(|b| b == b'1').collect();
        let cases = [
            (
                Link::Logit,
                [0.29495528747935634, 1.6274412864846721],
                [
                    0.11043391431126116,
                    -0.025844608259870658,
                    0.21314840455187858,
                ],
                -28.400421293185833,
            ),
            (
                Link::Probit,
                [0.1679062833784072, 0.9596678795354557],
                [
                    0.03932715114091917,
                    -0.013229197148546137,
                    0.06342429453158804,
                ],
                -28.33379189766513,
            ),
        ];
        for (link, b, cov, llf) in cases {
            let fit = glm_hitmiss(&x, &hit, link).unwrap();
            assert!(
                close(fit.b0, b[0], 1e-8) && close(fit.b1, b[1], 1e-8),
                "{fit:?}"
            );
            let got = [fit.cov[0][0], fit.cov[0][1], fit.cov[1][1]];
            for i in 0..3 {
                assert!(
                    close(got[i], cov[i], 1e-7),
                    "{link:?} cov {i}: {} vs {}",
                    got[i],
                    cov[i]
                );
            }
            assert!(close(fit.loglik, llf, 1e-10), "{link:?}");
            assert_eq!(fit.hits, 41);
        }
    }

    /// Large synthetic hit/miss samples recover the parameters within 4
    /// standard errors under either link, and the curve passes POD = p at
    /// ln a_p.
    #[test]
    fn glm_recovers_the_parameters() {
        for (link, truth, seed) in [
            (Link::Logit, (-1.0, 2.5), 7),
            (Link::Probit, (-0.6, 1.4), 8),
        ] {
            let (x, hit) = hitmiss_data(3000, link, truth, seed);
            let fit = glm_hitmiss(&x, &hit, link).unwrap();
            let z0 = (fit.b0 - truth.0) / fit.cov[0][0].sqrt();
            let z1 = (fit.b1 - truth.1) / fit.cov[1][1].sqrt();
            assert!(
                z0.abs() < 4.0 && z1.abs() < 4.0,
                "{link:?}: {z0} {z1} {fit:?}"
            );
            let curve = fit.to_curve().unwrap();
            assert!((curve.pod(curve.ln_a_p(0.9)) - 0.9).abs() < 1e-12);
            assert!(close(
                curve.pod(0.7),
                test_cdf(link, fit.b0 + fit.b1 * 0.7),
                1e-13
            ));
            assert!(fit.iterations < 20, "{fit:?}");
        }
    }

    /// Separated data (complete, quasi-complete with a tie at the boundary,
    /// all hits, reversed) and the other input errors of the GLM; a falling
    /// fit has no POD curve.
    #[test]
    fn glm_errors() {
        let x = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0];
        let sep = |h: [bool; 6]| glm_hitmiss(&x, &h, Link::Logit);
        let (t, f) = (true, false);
        assert_eq!(sep([f, f, f, t, t, t]), Err(FitError::Separated));
        assert_eq!(sep([t, t, t, f, f, f]), Err(FitError::Separated));
        assert_eq!(sep([t; 6]), Err(FitError::Separated));
        assert_eq!(sep([f; 6]), Err(FitError::Separated));
        let tie = glm_hitmiss(
            &[0.0, 1.0, 2.0, 2.0, 3.0, 4.0],
            &[f, f, f, t, t, t],
            Link::Probit,
        );
        assert_eq!(tie, Err(FitError::Separated));
        assert_eq!(
            glm_hitmiss(&[1.0; 4], &[f, t, f, t], Link::Logit),
            Err(FitError::NoSpread)
        );
        assert_eq!(
            glm_hitmiss(&x, &[t, f], Link::Logit),
            Err(FitError::LengthMismatch { a: 6, responses: 2 })
        );
        assert_eq!(
            glm_hitmiss(&[0.0], &[t], Link::Logit),
            Err(FitError::TooFewPoints { got: 1, need: 2 })
        );
        // One overlap is enough for a fit; a falling one has no curve.
        let fit = glm_hitmiss(&x, &[t, t, f, t, f, f], Link::Logit).unwrap();
        assert!(fit.b1 < 0.0);
        assert!(matches!(
            fit.to_curve(),
            Err(FitError::NonPositiveSlope { .. })
        ));
    }

    /// The hit/miss curve's (μ, σ) covariance against finite differences of
    /// μ = −b₀/b₁ and σ = 1/b₁ written here, with a correlated (b₀, b₁).
    #[test]
    fn glm_curve_delta_method_matches_finite_differences() {
        let fit = GlmFit {
            link: Link::Logit,
            b0: -1.2,
            b1: 2.1,
            cov: [[0.09, -0.05], [-0.05, 0.07]],
            loglik: 0.0,
            deviance: 0.0,
            n: 100,
            hits: 50,
            iterations: 0,
        };
        let c = fit.to_curve().unwrap();
        let f = |b0: f64, b1: f64| [-b0 / b1, 1.0 / b1];
        let h = 1e-6;
        let d0 = f(fit.b0 + h, fit.b1)
            .iter()
            .zip(f(fit.b0 - h, fit.b1))
            .map(|(u, d)| (u - d) / (2.0 * h))
            .collect::<Vec<_>>();
        let d1 = f(fit.b0, fit.b1 + h)
            .iter()
            .zip(f(fit.b0, fit.b1 - h))
            .map(|(u, d)| (u - d) / (2.0 * h))
            .collect::<Vec<_>>();
        for i in 0..2 {
            for j in 0..2 {
                let (gi, gj) = ([d0[i], d1[i]], [d0[j], d1[j]]);
                let want: f64 = (0..2)
                    .flat_map(|k| (0..2).map(move |l| (k, l)))
                    .map(|(k, l)| gi[k] * fit.cov[k][l] * gj[l])
                    .sum();
                assert!(
                    (c.cov[i][j] - want).abs() < 1e-9,
                    "cov[{i}][{j}] {} vs {want}",
                    c.cov[i][j]
                );
            }
        }
        assert!(close(c.mu, 1.2 / 2.1, 1e-15) && close(c.sigma, 1.0 / 2.1, 1e-15));
        assert_eq!(c.link, Link::Logit);
    }

    /// The profile log-likelihood of x_p, written here: golden-section
    /// search over b₁ ∈ (0, b_max] of Σ ln F(±(z_p + b₁(x − x_p))).
    fn test_profile(x: &[f64], hit: &[bool], link: Link, p: f64, xp: f64, b_max: f64) -> f64 {
        let zp = match link {
            Link::Logit => (p / (1.0 - p)).ln(),
            Link::Probit => crate::study::dist::quantile(p),
        };
        let ll = |b: f64| -> f64 {
            x.iter()
                .zip(hit)
                .map(|(x, &h)| {
                    let f = test_cdf(link, zp + b * (x - xp));
                    if h {
                        f.ln()
                    } else {
                        (1.0 - f).ln()
                    }
                })
                .sum()
        };
        let g = (5f64.sqrt() - 1.0) / 2.0;
        let (mut a, mut b) = (0.0, b_max);
        while b - a > 1e-13 * b_max {
            let (c, d) = (b - g * (b - a), a + g * (b - a));
            if ll(c) > ll(d) {
                b = d
            } else {
                a = c
            }
        }
        ll(0.5 * (a + b))
    }

    /// The LR bound's profile deviance, recomputed with the test's own
    /// profile, equals χ²₁(0.90) = 2.7055 to 1e-8 (both links); the bound
    /// lies above ln â₉₀.
    #[test]
    fn lr_bound_sits_on_the_chi2_cut() {
        for (link, seed) in [(Link::Logit, 9), (Link::Probit, 10)] {
            let (x, hit) = hitmiss_data(80, link, (-1.0, 2.0), seed);
            let fit = glm_hitmiss(&x, &hit, link).unwrap();
            let up = lr_upper_ln_a_p(&x, &hit, link, &fit, 0.9, 0.95).unwrap();
            let x90 = fit.to_curve().unwrap().ln_a_p(0.9);
            assert!(up > x90, "{up} vs {x90}");
            let l_hat = test_profile(&x, &hit, link, 0.9, x90, 20.0 * fit.b1);
            assert!(
                (l_hat - fit.loglik).abs() < 1e-9,
                "{l_hat} vs {}",
                fit.loglik
            );
            let d = 2.0 * (fit.loglik - test_profile(&x, &hit, link, 0.9, up, 20.0 * fit.b1));
            assert!(
                (d - 2.705543454095404).abs() < 1e-8,
                "{link:?}: deviance {d}"
            );
        }
    }

    /// The LR and Wald (delta-method) upper bounds' margins above ln â₉₀
    /// agree within 5 % on 5000 points and differ by more than 15 % on 25.
    #[test]
    fn lr_and_wald_bounds_agree_on_large_samples_only() {
        let margins = |n: usize, seed: u64| {
            let (x, hit) = hitmiss_data(n, Link::Logit, (-1.0, 2.0), seed);
            let fit = glm_hitmiss(&x, &hit, Link::Logit).unwrap();
            let curve = fit.to_curve().unwrap();
            let lr = lr_upper_ln_a_p(&x, &hit, Link::Logit, &fit, 0.9, 0.95).unwrap();
            (
                lr - curve.ln_a_p(0.9),
                curve.ln_a_p_upper(0.9, 0.95) - curve.ln_a_p(0.9),
            )
        };
        let (lr, wald) = margins(5000, 11);
        assert!(
            (lr / wald - 1.0).abs() < 0.05,
            "n 5000: LR {lr} Wald {wald}"
        );
        let (lr, wald) = margins(25, 12);
        assert!((lr / wald - 1.0).abs() > 0.15, "n 25: LR {lr} Wald {wald}");
    }

    /// A weak trend (the slope's own LR statistic under the cut) leaves the
    /// LR confidence set unbounded above; the input errors of the bound.
    #[test]
    fn lr_bound_unbounded_and_errors() {
        let x: Vec<f64> = (0..12).map(|i| i as f64 / 4.0).collect();
        let hit: Vec<bool> = "010010100111".bytes().map(|b| b == b'1').collect();
        let fit = glm_hitmiss(&x, &hit, Link::Logit).unwrap();
        // The intercept-only fit, P(hit) = k/n: the profile's limit far out.
        let (k, n) = (hit.iter().filter(|&&h| h).count() as f64, hit.len() as f64);
        let flat = k * (k / n).ln() + (n - k) * (1.0 - k / n).ln();
        let slope_lr = 2.0 * (fit.loglik - flat);
        assert!(
            fit.b1 > 0.0 && slope_lr < 2.705543454095404,
            "LR of the slope {slope_lr}"
        );
        assert_eq!(
            lr_upper_ln_a_p(&x, &hit, Link::Logit, &fit, 0.9, 0.95),
            Err(FitError::Unbounded)
        );
        let lr = |link, p, conf| lr_upper_ln_a_p(&x, &hit, link, &fit, p, conf);
        assert_eq!(lr(Link::Probit, 0.9, 0.95), Err(FitError::FitMismatch));
        assert_eq!(
            lr(Link::Logit, 1.0, 0.95),
            Err(FitError::BadProbability { value: 1.0 })
        );
        assert_eq!(
            lr(Link::Logit, 0.9, 0.4),
            Err(FitError::BadProbability { value: 0.4 })
        );
        let other = glm_hitmiss(&x[1..], &hit[1..], Link::Logit).unwrap();
        assert_eq!(
            lr_upper_ln_a_p(&x, &hit, Link::Logit, &other, 0.9, 0.95),
            Err(FitError::FitMismatch)
        );
    }

    /// The links against reference values, F(F⁻¹(p)) = p, and their JSON
    /// names.
    #[test]
    fn links() {
        assert!(close(Link::Logit.cdf(1.0), 0.7310585786300049, 1e-15));
        assert!(close(Link::Probit.cdf(1.0), 0.8413447460685429, 1e-15));
        assert!(close(Link::Logit.quantile(0.9), 9f64.ln(), 1e-15));
        assert!(close(Link::Probit.quantile(0.9), 1.2815515655446004, 1e-15));
        for link in [Link::Logit, Link::Probit] {
            for p in [1e-8, 0.1, 0.5, 0.75, 0.99] {
                assert!(close(link.cdf(link.quantile(p)), p, 1e-12), "{link:?} {p}");
            }
            let (h, dh) = link.hazard(-0.3);
            assert!(close(h, link.pdf(-0.3) / link.cdf(-0.3), 1e-14));
            let e = 1e-6;
            assert!(
                ((link.hazard(-0.3 + e).0 - link.hazard(-0.3 - e).0) / (2.0 * e) - dh).abs() < 1e-8
            );
            assert!(
                close(link.ln_cdf(-50.0), link.cdf(-50.0).ln(), 1e-12),
                "{link:?}"
            );
        }
        assert_eq!(serde_json::to_string(&Link::Logit).unwrap(), "\"logit\"");
        assert_eq!(serde_json::to_string(&Link::Probit).unwrap(), "\"probit\"");
    }
}
