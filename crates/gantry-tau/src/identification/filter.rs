//! Zero-phase low-pass filtering and numerical differentiation of uniformly sampled signals.
//!
//! The filter is a Butterworth low-pass of even order $N$ (default 4) designed by the bilinear
//! transform with the cutoff pre-warped ($K = \tan(\pi f_c/f_s)$), as $N/2$ second-order
//! sections with $Q_k = 1/(2\sin(\pi(2k-1)/(2N)))$:
//! $$b = \frac{K^2}{1 + K/Q + K^2}(1, 2, 1),\quad a = \Big(1, \frac{2(K^2-1)}{1 + K/Q + K^2}, \frac{1 - K/Q + K^2}{1 + K/Q + K^2}\Big).$$
//! It is run forward and then backward over the signal ("filtfilt"): no phase shift, magnitude
//! $|H|^2 = 1/(1 + (f/f_c)^{2N})$ (−6 dB at $f_c$). Both ends are extended by the odd
//! reflection $2x_0 - x_i$ over $3 f_s/f_c$ samples (at most the signal length) so that the
//! start-up transient falls outside the signal; callers still drop a margin at each end.

/// One second-order section, direct form II transposed.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Section {
    b: [f64; 3],
    a: [f64; 2],
}

/// A digital Butterworth low-pass as second-order sections.
#[derive(Clone, Debug, PartialEq)]
pub struct Butterworth {
    sections: Vec<Section>,
    /// Padding length of [`Butterworth::filtfilt`], samples.
    pad: usize,
}

impl Butterworth {
    /// The low-pass of even `order` ≥ 2 with cutoff `cutoff` (Hz) at sample rate `rate` (Hz),
    /// or `None` unless $0 < f_c < f_s/2$ and the order is even and ≤ 16.
    #[must_use]
    pub fn low_pass(order: usize, cutoff: f64, rate: f64) -> Option<Self> {
        if !((2..=16).contains(&order) && order.is_multiple_of(2)) {
            return None;
        }
        if !(cutoff > 0.0 && rate.is_finite() && cutoff < 0.5 * rate) {
            return None;
        }
        let k = (std::f64::consts::PI * cutoff / rate).tan();
        let n = order as f64;
        let sections = (1..=order / 2)
            .map(|i| {
                let q =
                    1.0 / (2.0 * (std::f64::consts::PI * (2.0 * i as f64 - 1.0) / (2.0 * n)).sin());
                let norm = 1.0 / (1.0 + k / q + k * k);
                let b0 = k * k * norm;
                Section {
                    b: [b0, 2.0 * b0, b0],
                    a: [2.0 * (k * k - 1.0) * norm, (1.0 - k / q + k * k) * norm],
                }
            })
            .collect();
        let pad = (3.0 * rate / cutoff).ceil() as usize;
        Some(Self { sections, pad })
    }

    /// Filters `m` interleaved signals in place, forward then backward: `data` holds `n`
    /// samples of `m` values each (sample-major, `data[k * m + j]` is signal `j` at sample
    /// `k`). Signals whose `active[j]` is `false` are left as they are (constant or zero
    /// signals, which the filter would return unchanged).
    ///
    /// The padded signal is never built: the forward pass runs over the front extension
    /// computed on the fly (its outputs are not needed), then over `data` in place, then over
    /// the end extension (kept, `pad` samples); the backward pass runs over that and `data`
    /// (its outputs over the front extension would be dropped, so it stops there).
    pub fn filtfilt(&self, data: &mut [f64], m: usize, active: &[bool]) {
        if m == 0 || data.len() < m {
            return;
        }
        let n = data.len() / m;
        let pad = self.pad.min(n - 1);
        let idx: Vec<usize> = (0..m).filter(|&j| active[j]).collect();
        let w = idx.len();
        if w == 0 {
            return;
        }
        let at = |data: &[f64], k: usize, c: usize| data[k * m + idx[c]];
        let first: Vec<f64> = (0..w).map(|c| at(data, 0, c)).collect();
        let last: Vec<f64> = (0..w).map(|c| at(data, n - 1, c)).collect();
        // The end extension 2x_{n−1} − x_{n−2−i} from the unfiltered values.
        let mut tail = vec![0.0; pad * w];
        for i in 0..pad {
            for c in 0..w {
                tail[i * w + c] = 2.0 * last[c] - at(data, n - 2 - i, c);
            }
        }
        let mut row = vec![0.0; w];
        let mut cascade = Cascade::new(&self.sections, w);
        // Forward: the front extension 2x_0 − x_i, i = pad … 1, then the data, then the end.
        for (c, v) in row.iter_mut().enumerate() {
            *v = if pad > 0 {
                2.0 * first[c] - at(data, pad, c)
            } else {
                first[c]
            };
        }
        cascade.start(&row);
        for i in (0..pad).rev() {
            for (c, v) in row.iter_mut().enumerate() {
                *v = 2.0 * first[c] - at(data, i + 1, c);
            }
            cascade.step(&mut row);
        }
        for k in 0..n {
            step_at(&mut cascade, &mut data[k * m..(k + 1) * m], &idx, &mut row);
        }
        for t in tail.chunks_exact_mut(w) {
            cascade.step(t);
        }
        // Backward from the end of the extension.
        match tail.rchunks_exact(w).next() {
            Some(end) => row.copy_from_slice(end),
            None => {
                for (v, &j) in row.iter_mut().zip(&idx) {
                    *v = data[(n - 1) * m + j];
                }
            }
        }
        cascade.start(&row);
        for t in tail.chunks_exact_mut(w).rev() {
            cascade.step(t);
        }
        for k in (0..n).rev() {
            step_at(&mut cascade, &mut data[k * m..(k + 1) * m], &idx, &mut row);
        }
    }

    /// Filters one signal in place (see [`Butterworth::filtfilt`]).
    pub fn filtfilt_one(&self, x: &mut [f64]) {
        self.filtfilt(x, 1, &[true]);
    }
}

/// One sample `src` (all `m` signals) through `cascade`: the active signals `idx` in place
/// when they are all of them, else gathered into `row` and back.
#[inline]
fn step_at(cascade: &mut Cascade, src: &mut [f64], idx: &[usize], row: &mut [f64]) {
    if idx.len() == src.len() {
        cascade.step(src);
        return;
    }
    for (v, &j) in row.iter_mut().zip(idx) {
        *v = src[j];
    }
    cascade.step(row);
    for (v, &j) in row.iter().zip(idx) {
        src[j] = *v;
    }
}

/// The cascade of second-order sections over `w` signals at a time, with its state.
struct Cascade<'a> {
    sections: &'a [Section],
    w: usize,
    z1: Vec<f64>,
    z2: Vec<f64>,
}

impl<'a> Cascade<'a> {
    fn new(sections: &'a [Section], w: usize) -> Self {
        Self {
            sections,
            w,
            z1: vec![0.0; sections.len() * w],
            z2: vec![0.0; sections.len() * w],
        }
    }

    /// Each section at its steady state for the constant input `x0` (one value per signal):
    /// a step from rest would ring through the padding. DF2T with DC gain 1 puts out `x0`.
    fn start(&mut self, x0: &[f64]) {
        let w = self.w;
        for (s, sec) in self.sections.iter().enumerate() {
            let [b0, _, b2] = sec.b;
            let a2 = sec.a[1];
            for (c, &x) in x0.iter().enumerate() {
                self.z1[s * w + c] = x - b0 * x;
                self.z2[s * w + c] = b2 * x - a2 * x;
            }
        }
    }

    /// One sample of every signal through the cascade, in place (direct form II transposed).
    #[inline]
    fn step(&mut self, row: &mut [f64]) {
        let w = self.w;
        for (s, sec) in self.sections.iter().enumerate() {
            let [b0, b1, b2] = sec.b;
            let [a1, a2] = sec.a;
            let z1s = &mut self.z1[s * w..(s + 1) * w];
            let z2s = &mut self.z2[s * w..(s + 1) * w];
            for ((xi, p), q) in row.iter_mut().zip(z1s.iter_mut()).zip(z2s.iter_mut()) {
                let input = *xi;
                let y = b0 * input + *p;
                *p = b1 * input - a1 * y + *q;
                *q = b2 * input - a2 * y;
                *xi = y;
            }
        }
    }
}

/// Central differences of uniformly sampled `q` (spacing `h`, s): $\dot q_k = (q_{k+1} - q_{k-1})/2h$,
/// $\ddot q_k = (q_{k+1} - 2q_k + q_{k-1})/h^2$; the end samples copy their neighbours'
/// (callers drop them).
#[must_use]
pub fn central_differences(q: &[f64], h: f64) -> (Vec<f64>, Vec<f64>) {
    let n = q.len();
    let mut qd = vec![0.0; n];
    let mut qdd = vec![0.0; n];
    if n < 3 {
        return (qd, qdd);
    }
    for k in 1..n - 1 {
        qd[k] = (q[k + 1] - q[k - 1]) / (2.0 * h);
        qdd[k] = (q[k + 1] - 2.0 * q[k] + q[k - 1]) / (h * h);
    }
    qd[0] = qd[1];
    qdd[0] = qdd[1];
    qd[n - 1] = qd[n - 2];
    qdd[n - 1] = qdd[n - 2];
    (qd, qdd)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// DC passes unchanged; a sine at the cutoff comes out at half its amplitude (−6 dB, two
    /// passes of −3 dB) without phase shift; at twice the cutoff at $1/(1 + 2^8)$ (order 4).
    /// Tolerances: the discrete filter's response away from the ends, 1e-3 of the amplitude.
    #[test]
    fn zero_phase_response() {
        let rate = 1000.0;
        let f = Butterworth::low_pass(4, 10.0, rate).unwrap();
        let mut dc = vec![3.0; 2000];
        f.filtfilt_one(&mut dc);
        assert!(dc.iter().all(|v| (v - 3.0).abs() < 1e-9));
        for (freq, gain) in [(10.0, 0.5), (20.0, 1.0 / (1.0 + 256.0))] {
            let mut x: Vec<f64> = (0..4000)
                .map(|k| (2.0 * std::f64::consts::PI * freq * k as f64 / rate).sin())
                .collect();
            let orig = x.clone();
            f.filtfilt_one(&mut x);
            for k in 1000..3000 {
                assert!(
                    (x[k] - gain * orig[k]).abs() < 1e-3,
                    "{freq} Hz at {k}: {} vs {}",
                    x[k],
                    gain * orig[k]
                );
            }
        }
        assert!(Butterworth::low_pass(3, 10.0, rate).is_none());
        assert!(Butterworth::low_pass(4, 600.0, rate).is_none());
    }

    /// The in-place filtfilt equals the textbook one on the padded signal (built in full,
    /// each pass from its steady state) exactly, for several signals (one inactive), short
    /// signals (padding clipped to the length) and order 2 and 6.
    #[test]
    fn in_place_equals_the_padded_reference() {
        fn reference(f: &Butterworth, x: &[f64]) -> Vec<f64> {
            let n = x.len();
            let pad = f.pad.min(n - 1);
            let mut ext: Vec<f64> = (0..pad).rev().map(|i| 2.0 * x[0] - x[i + 1]).collect();
            ext.extend_from_slice(x);
            ext.extend((0..pad).map(|i| 2.0 * x[n - 1] - x[n - 2 - i]));
            for backward in [false, true] {
                if backward {
                    ext.reverse();
                }
                let mut c = Cascade::new(&f.sections, 1);
                c.start(&ext[..1]);
                for v in &mut ext {
                    let mut row = [*v];
                    c.step(&mut row);
                    *v = row[0];
                }
                if backward {
                    ext.reverse();
                }
            }
            ext[pad..pad + n].to_vec()
        }
        for (order, n) in [(4, 500), (2, 40), (6, 7), (4, 2)] {
            let f = Butterworth::low_pass(order, 20.0, 1000.0).unwrap();
            let signals: Vec<Vec<f64>> = (0..3)
                .map(|j| {
                    (0..n)
                        .map(|k| (0.01 * (k * (j + 1)) as f64).sin() + 0.1 * j as f64)
                        .collect()
                })
                .collect();
            let mut data: Vec<f64> = (0..n)
                .flat_map(|k| signals.iter().map(move |s| s[k]))
                .collect();
            f.filtfilt(&mut data, 3, &[true, false, true]);
            for j in 0..3 {
                let expected = if j == 1 {
                    signals[1].clone()
                } else {
                    reference(&f, &signals[j])
                };
                let got: Vec<f64> = (0..n).map(|k| data[3 * k + j]).collect();
                assert_eq!(got, expected, "order {order}, n {n}, signal {j}");
            }
        }
    }

    /// Central differences of a cubic are exact in the interior.
    #[test]
    fn differences_of_a_cubic() {
        let h = 1e-3;
        let q: Vec<f64> = (0..100).map(|k| (k as f64 * h).powi(3)).collect();
        let (qd, qdd) = central_differences(&q, h);
        for k in 1..99 {
            let t = k as f64 * h;
            assert!((qd[k] - (3.0 * t * t + h * h)).abs() < 1e-9);
            assert!((qdd[k] - 6.0 * t).abs() < 1e-6);
        }
    }
}
