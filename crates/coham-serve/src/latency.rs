//! The server's own latency histogram: from a sample's arrival (the `recv` returning) to its
//! command leaving (the `send` returning) in lockstep, from the cycle's deadline to its command
//! leaving on the internal clock. Microsecond buckets up to 10 ms, then one overflow bucket
//! (the exact maximum is kept beside it); allocated once, nothing per sample.

use std::time::Duration;

/// Microsecond buckets before the overflow bucket.
const BUCKETS: usize = 10_000;

/// A latency histogram.
pub struct Latency {
    counts: Box<[u32]>,
    n: u64,
    max_ns: u64,
}

/// Percentiles of a histogram [us] (upper bucket edges: "at most").
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LatencySummary {
    /// Samples.
    pub n: u64,
    /// Median.
    pub p50_us: f64,
    /// 99th percentile.
    pub p99_us: f64,
    /// 99.9th percentile.
    pub p999_us: f64,
    /// The largest.
    pub max_us: f64,
}

impl Default for Latency {
    fn default() -> Self {
        Latency {
            counts: vec![0u32; BUCKETS + 1].into_boxed_slice(),
            n: 0,
            max_ns: 0,
        }
    }
}

impl Latency {
    /// Count one latency.
    pub fn record(&mut self, d: Duration) {
        let ns = u64::try_from(d.as_nanos()).unwrap_or(u64::MAX);
        let bucket = ((ns / 1000) as usize).min(BUCKETS);
        self.counts[bucket] = self.counts[bucket].saturating_add(1);
        self.n += 1;
        self.max_ns = self.max_ns.max(ns);
    }

    /// The `q` quantile [us] (the upper edge of its bucket; the maximum beyond 10 ms).
    pub fn quantile_us(&self, q: f64) -> f64 {
        if self.n == 0 {
            return f64::NAN;
        }
        let rank = ((q * self.n as f64).ceil() as u64).clamp(1, self.n);
        let mut seen = 0u64;
        for (k, c) in self.counts.iter().enumerate() {
            seen += u64::from(*c);
            if seen >= rank {
                return if k == BUCKETS {
                    self.max_ns as f64 / 1e3
                } else {
                    ((k + 1) as f64).min(self.max_ns as f64 / 1e3)
                };
            }
        }
        self.max_ns as f64 / 1e3
    }

    /// p50, p99, p99.9 and the maximum.
    pub fn summary(&self) -> LatencySummary {
        LatencySummary {
            n: self.n,
            p50_us: self.quantile_us(0.5),
            p99_us: self.quantile_us(0.99),
            p999_us: self.quantile_us(0.999),
            max_us: self.max_ns as f64 / 1e3,
        }
    }
}

impl core::fmt::Display for LatencySummary {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        if self.n == 0 {
            return write!(f, "no cycles");
        }
        write!(
            f,
            "p50 {:.0} us, p99 {:.0} us, p99.9 {:.0} us, max {:.0} us over {} cycles; \
             FAA Part 60 allows 100 ms (150 ms by level) from control input to motion: \
             p99.9 is {:.2} % of 100 ms",
            self.p50_us,
            self.p99_us,
            self.p999_us,
            self.max_us,
            self.n,
            self.p999_us / 1e3
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_of_a_known_spread() {
        let mut l = Latency::default();
        for us in 1..=1000u64 {
            l.record(Duration::from_micros(us) - Duration::from_nanos(500));
        }
        l.record(Duration::from_millis(25));
        let s = l.summary();
        assert_eq!(s.n, 1001);
        assert_eq!(s.p50_us, 501.0, "{s:?}");
        assert_eq!(s.p99_us, 991.0);
        assert_eq!(s.p999_us, 1000.0);
        assert_eq!(s.max_us, 25_000.0);
        assert!(Latency::default().quantile_us(0.5).is_nan());
    }
}
