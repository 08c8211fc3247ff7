//! Axes: ranges widened to nice numbers, tick steps and labels.

/// An axis: its range and its ticks (value, label).
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Axis {
    pub(super) lo: f64,
    pub(super) hi: f64,
    pub(super) ticks: Vec<(f64, String)>,
}

impl Axis {
    /// From a fixed range if valid, else from the data widened to the ticks around it,
    /// else [0, 1].
    pub(super) fn new(fixed: Option<(f64, f64)>, data: Option<(f64, f64)>) -> Axis {
        if let Some((lo, hi)) = fixed {
            let mag = lo.abs().max(hi.abs());
            if lo.is_finite() && hi.is_finite() && hi - lo > 1e-9 * mag && (hi - lo).is_finite() {
                let step = nice_step(hi - lo);
                return Axis {
                    lo,
                    hi,
                    ticks: ticks(lo, hi, step),
                };
            }
        }
        let (lo, hi) = widen(data.unwrap_or((0.0, 1.0)));
        let step = nice_step(hi - lo);
        let (lo2, hi2) = ((lo / step).floor() * step, (hi / step).ceil() * step);
        let (lo, hi) = if lo2.is_finite() && hi2.is_finite() && lo2 < hi2 {
            (lo2, hi2)
        } else {
            (lo, hi)
        };
        Axis {
            lo,
            hi,
            ticks: ticks(lo, hi, step),
        }
    }
}

/// A range with lo < hi and a finite span: one value is widened by 10% of its
/// magnitude (by 1 at zero), a span below 1e-9 of the magnitude likewise, an
/// overflowing span is halved at both ends.
pub(super) fn widen((lo, hi): (f64, f64)) -> (f64, f64) {
    if !(lo.is_finite() && hi.is_finite()) {
        return (0.0, 1.0);
    }
    let (lo, hi) = if lo <= hi { (lo, hi) } else { (hi, lo) };
    let mag = lo.abs().max(hi.abs());
    if hi - lo <= 1e-9 * mag || hi == lo {
        let mid = 0.5 * lo + 0.5 * hi;
        let d = if mag > 0.0 { 0.1 * mag } else { 1.0 };
        return (mid - d, mid + d);
    }
    if !(hi - lo).is_finite() {
        return (0.5 * lo, 0.5 * hi);
    }
    (lo, hi)
}

/// A step of 1, 2 or 5 times a power of ten giving about 5 to 10 intervals over `span`.
pub(super) fn nice_step(span: f64) -> f64 {
    if !(span.is_finite() && span > 0.0) {
        return 1.0;
    }
    let raw = span / 6.0;
    let mag = 10f64.powf(raw.log10().floor());
    let norm = raw / mag;
    let f = if norm < 1.5 {
        1.0
    } else if norm < 3.0 {
        2.0
    } else if norm < 7.0 {
        5.0
    } else {
        10.0
    };
    let step = f * mag;
    if step.is_finite() && step > 0.0 {
        step
    } else {
        span / 6.0
    }
}

/// Ticks at the multiples of `step` in [lo, hi] (at most 100), with labels.
pub(super) fn ticks(lo: f64, hi: f64, step: f64) -> Vec<(f64, String)> {
    let mut out = Vec::new();
    if !(lo.is_finite() && hi.is_finite() && step.is_finite() && step > 0.0 && lo < hi) {
        return out;
    }
    let k0 = (lo / step - 1e-9).ceil();
    let k1 = (hi / step + 1e-9).floor();
    if !(k0.is_finite() && k1.is_finite()) || k1 - k0 > 100.0 {
        return out;
    }
    let mag = lo.abs().max(hi.abs());
    // An integer count: k0 + 1 may equal k0 when |lo / step| is beyond 2^53.
    for i in 0..=((k1 - k0).max(-1.0) + 1.0) as usize {
        let k = k0 + i as f64;
        if k > k1 {
            break;
        }
        let v = k * step;
        out.push((v, tick_label(v, step, mag)));
    }
    out
}

/// A tick label with as many digits as the step needs: fixed notation for magnitudes
/// in [1e-3, 1e6), scientific outside; never "-0".
pub(super) fn tick_label(v: f64, step: f64, mag: f64) -> String {
    let v = if v.abs() < 1e-9 * step { 0.0 } else { v };
    if !(1e-3..1e6).contains(&mag) {
        if v == 0.0 {
            return "0".to_string();
        }
        let digits = (v.abs().log10().floor() - step.log10().floor()).clamp(0.0, 6.0) as usize;
        return format!("{v:.digits$e}");
    }
    let decimals = (-(step.log10().floor())).clamp(0.0, 12.0) as usize;
    let s = format!("{v:.decimals$}");
    if s.trim_start_matches('-').chars().all(|c| c == '0' || c == '.') {
        // -0, -0.00
        s.trim_start_matches('-').to_string()
    } else {
        s
    }
}
