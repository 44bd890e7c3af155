//! The stretch colours: viridis on a logarithmic scale, and nice tick values.

/// Viridis (perceptually uniform, colour-blind friendly) at `t` in [0, 1] (clamped; NaN gives
/// the bottom colour), from `colorous`'s port of d3-scale-chromatic's table.
pub fn viridis(t: f64) -> [u8; 3] {
    let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
    let c = colorous::VIRIDIS.eval_continuous(t);
    [c.r, c.g, c.b]
}

/// Maps stretch values to colours: viridis over ln(value) from `lo` (bottom, dark purple) to
/// `hi` (top, yellow); values outside [lo, hi] get the end colours.
///
/// A log scale treats a stretch of 2 and one of ½ as equally far from 1 and keeps both a
/// near-isometric map (values 0.98–1.05) and a badly folded one (values up to 10⁴) readable.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StretchScale {
    /// Bottom of the scale (> 0).
    pub lo: f64,
    /// Top of the scale (> lo).
    pub hi: f64,
}

impl StretchScale {
    /// The scale [lo, hi]; `None` unless 0 < lo < hi, both finite.
    pub fn new(lo: f64, hi: f64) -> Option<StretchScale> {
        (lo.is_finite() && hi.is_finite() && lo > 0.0 && hi > lo).then_some(StretchScale { lo, hi })
    }

    /// Position of `value` on the scale, in [0, 1] (clamped; NaN and non-positive values
    /// give 0).
    pub fn position(&self, value: f64) -> f64 {
        if value.is_nan() || value <= 0.0 {
            return 0.0;
        }
        ((value.ln() - self.lo.ln()) / (self.hi.ln() - self.lo.ln())).clamp(0.0, 1.0)
    }

    /// The colour of `value`.
    pub fn color(&self, value: f64) -> [u8; 3] {
        viridis(self.position(value))
    }

    /// The value at position `t` in [0, 1].
    pub fn value_at(&self, t: f64) -> f64 {
        (self.lo.ln() + t * (self.hi.ln() - self.lo.ln())).exp()
    }
}

/// A tick of a colour bar ([`nice_ticks`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Tick {
    /// Where the tick stands, in the units of the scale (stretch values).
    pub value: f64,
    /// Its label: `value` with as many decimals as the ticks' step needs.
    pub label: String,
}

/// Ticks for a log axis over [lo, hi], increasing: "nice" linear steps (1, 2, 2.5 or 5 × 10ᵏ,
/// about `target` ticks) when hi/lo < 10, else 1, 2, 5 × 10ᵏ. Every tick lies in [lo, hi];
/// the labels have as many decimals as the step needs.
pub fn nice_ticks(lo: f64, hi: f64, target: usize) -> Vec<Tick> {
    if !(lo > 0.0 && hi > lo && hi.is_finite()) {
        return Vec::new();
    }
    let inside = |v: f64| v >= lo * (1.0 - 1e-12) && v <= hi * (1.0 + 1e-12);
    if hi / lo < 10.0 {
        let raw = (hi - lo) / target.max(2) as f64;
        let mag = 10f64.powf(raw.log10().floor());
        let step = [1.0, 2.0, 2.5, 5.0, 10.0]
            .iter()
            .map(|m| m * mag)
            .find(|s| *s >= raw * (1.0 - 1e-9))
            .unwrap_or(10.0 * mag);
        let mut decimals = (-step.log10().floor()).max(0.0) as usize;
        if ((step / 10f64.powf(step.log10().floor())) - 2.5).abs() < 1e-9 {
            decimals += 1;
        }
        let mut ticks = Vec::new();
        let mut k = (lo / step).ceil();
        while k * step <= hi * (1.0 + 1e-12) && ticks.len() < 50 {
            let v = k * step;
            if inside(v) {
                ticks.push(Tick {
                    value: v,
                    label: format!("{v:.decimals$}"),
                });
            }
            k += 1.0;
        }
        ticks
    } else {
        let mut ticks = Vec::new();
        let mut e = lo.log10().floor() as i32;
        while ticks.len() < 60 {
            let base = 10f64.powi(e);
            if base > hi * 10.0 {
                break;
            }
            for m in [1.0, 2.0, 5.0] {
                let v = m * base;
                if inside(v) {
                    let decimals = (-e).max(0) as usize;
                    ticks.push(Tick {
                        value: v,
                        label: format!("{v:.decimals$}"),
                    });
                }
            }
            e += 1;
        }
        ticks
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn viridis_ends_and_monotone_lightness() {
        assert_eq!(viridis(0.0), [68, 1, 84]);
        assert_eq!(viridis(1.0), [253, 231, 37]);
        assert_eq!(viridis(f64::NAN), viridis(0.0));
        let luma =
            |c: [u8; 3]| 0.3 * f64::from(c[0]) + 0.59 * f64::from(c[1]) + 0.11 * f64::from(c[2]);
        let mut last = -1.0;
        for k in 0..=20 {
            let l = luma(viridis(k as f64 / 20.0));
            assert!(l > last, "lightness must increase along viridis");
            last = l;
        }
    }

    #[test]
    fn scale_is_logarithmic_and_clamped() {
        let s = StretchScale::new(0.5, 2.0).unwrap();
        assert!((s.position(1.0) - 0.5).abs() < 1e-12);
        assert_eq!(s.position(100.0), 1.0);
        assert_eq!(s.position(0.1), 0.0);
        assert_eq!(s.position(f64::NAN), 0.0);
        assert!((s.value_at(0.5) - 1.0).abs() < 1e-12);
        assert!(StretchScale::new(1.0, 1.0).is_none());
        assert!(StretchScale::new(0.0, 1.0).is_none());
        assert!(StretchScale::new(1.0, f64::INFINITY).is_none());
    }

    #[test]
    fn ticks_are_nice_and_inside() {
        let t = nice_ticks(1.0, 1.05, 5);
        let labels: Vec<&str> = t.iter().map(|t| t.label.as_str()).collect();
        assert_eq!(labels, ["1.00", "1.01", "1.02", "1.03", "1.04", "1.05"]);
        let t = nice_ticks(0.9, 3.7, 6);
        let labels: Vec<&str> = t.iter().map(|t| t.label.as_str()).collect();
        assert_eq!(labels, ["1.0", "1.5", "2.0", "2.5", "3.0", "3.5"]);
        let t = nice_ticks(0.8, 13000.0, 5);
        let labels: Vec<&str> = t.iter().map(|t| t.label.as_str()).collect();
        assert_eq!(labels[0], "1");
        assert!(labels.contains(&"10000") && labels.contains(&"5"));
        assert!(t.iter().all(|t| (0.8..=13000.0).contains(&t.value)));
        assert!(nice_ticks(2.0, 1.0, 5).is_empty());
    }
}
