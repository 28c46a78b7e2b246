//! Gauss–Legendre quadrature nodes and weights (Newton iteration on the Legendre recurrence,
//! accurate to rounding for any order used here).

/// Nodes and weights of the n-point Gauss–Legendre rule on [0, 1].
pub fn gauss_legendre_01(n: usize) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        // Initial guess (Tricomi) and Newton on P_n.
        let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, x);
            for k in 2..=n {
                let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            let pn = if n == 0 {
                1.0
            } else if n == 1 {
                x
            } else {
                p1
            };
            let pm = if n == 1 { 1.0 } else { p0 };
            dp = n as f64 * (x * pn - pm) / (x * x - 1.0);
            let dx = pn / dp;
            x -= dx;
            if dx.abs() < 1e-16 {
                break;
            }
        }
        let w = 2.0 / ((1.0 - x * x) * dp * dp);
        out.push((0.5 * (1.0 - x), 0.5 * w));
    }
    out.sort_by(|a, b| a.0.total_cmp(&b.0));
    out
}

/// Integrate `f` over [a, b] with `segments` equal panels of the n-point rule.
pub fn integrate(rule: &[(f64, f64)], a: f64, b: f64, segments: usize, mut f: impl FnMut(f64) -> f64) -> f64 {
    let h = (b - a) / segments as f64;
    let mut sum = 0.0;
    for k in 0..segments {
        let x0 = a + h * k as f64;
        for &(s, w) in rule {
            sum += w * f(x0 + h * s);
        }
    }
    sum * h
}
