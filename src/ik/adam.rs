//! The authors' optimiser (faithful mode): Adam with TensorFlow's default moments on the
//! squashed variable `x`, `q = sigmoid(x) (q_u − q_l) + q_l`.

/// Adam's state for one variable vector.
#[derive(Clone, Debug, PartialEq)]
pub struct Adam {
    pub learning_rate: f64,
    pub beta1: f64,
    pub beta2: f64,
    pub epsilon: f64,
    pub m: Vec<f64>,
    pub v: Vec<f64>,
    pub t: u32,
}

impl Adam {
    /// TensorFlow's defaults: β₁ = 0.9, β₂ = 0.999, ε = 1e-7.
    pub fn new(n: usize, learning_rate: f64) -> Adam {
        Adam { learning_rate, beta1: 0.9, beta2: 0.999, epsilon: 1e-7, m: vec![0.0; n], v: vec![0.0; n], t: 0 }
    }

    /// One update of `x` along the gradient `g`:
    /// `m ← β₁m + (1−β₁)g`, `v ← β₂v + (1−β₂)g²`, `x ← x − lr m̂/(√v̂ + ε)`.
    pub fn step(&mut self, x: &mut [f64], g: &[f64]) {
        self.t += 1;
        let (b1, b2) = (self.beta1, self.beta2);
        let c1 = 1.0 - b1.powi(self.t as i32);
        let c2 = 1.0 - b2.powi(self.t as i32);
        for i in 0..x.len() {
            self.m[i] = b1 * self.m[i] + (1.0 - b1) * g[i];
            self.v[i] = b2 * self.v[i] + (1.0 - b2) * g[i] * g[i];
            let m_hat = self.m[i] / c1;
            let v_hat = self.v[i] / c2;
            x[i] -= self.learning_rate * m_hat / (v_hat.sqrt() + self.epsilon);
        }
    }
}

pub fn sigmoid(x: f64) -> f64 {
    1.0 / (1.0 + (-x).exp())
}

/// `x = logit((q − q_l)/(q_u − q_l))`, the fraction kept inside (1e-9, 1 − 1e-9).
pub fn logit(q: f64, lower: f64, upper: f64) -> f64 {
    let s = ((q - lower) / (upper - lower)).clamp(1e-9, 1.0 - 1e-9);
    (s / (1.0 - s)).ln()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_step_moves_by_the_learning_rate_against_the_gradient_sign() {
        // After one step m̂ = g and v̂ = g², so Δx = −lr g/(|g| + ε).
        let mut adam = Adam::new(3, 0.1);
        let mut x = vec![1.0, -2.0, 0.5];
        let g = [4.0, -0.25, 1e-3];
        adam.step(&mut x, &g);
        let expected: Vec<f64> = [1.0, -2.0, 0.5].iter().zip(&g).map(|(x0, gi)| x0 - 0.1 * gi / (gi.abs() + 1e-7)).collect();
        for (a, b) in x.iter().zip(&expected) {
            assert!((a - b).abs() < 1e-15, "{a} vs {b}");
        }
        // Second step by hand.
        let g2 = [1.0, 1.0, -1.0];
        let mut by_hand = x.clone();
        for i in 0..3 {
            let m = 0.9 * (0.1 * g[i]) + 0.1 * g2[i];
            let v = 0.999 * (0.001 * g[i] * g[i]) + 0.001 * g2[i] * g2[i];
            let (mh, vh) = (m / (1.0 - 0.81), v / (1.0 - 0.999f64.powi(2)));
            by_hand[i] -= 0.1 * mh / (vh.sqrt() + 1e-7);
        }
        adam.step(&mut x, &g2);
        for (a, b) in x.iter().zip(&by_hand) {
            assert!((a - b).abs() < 1e-14, "{a} vs {b}");
        }
    }

    #[test]
    fn logit_inverts_the_squashing() {
        for q in [-2.0, 0.0, 1.3] {
            let x = logit(q, -2.8973, 2.8973);
            assert!((sigmoid(x) * (2.0 * 2.8973) - 2.8973 - q).abs() < 1e-12);
        }
    }
}
