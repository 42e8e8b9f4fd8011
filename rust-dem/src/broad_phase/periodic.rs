//! The periodic box: shortest separations and wrapping into the box.

use crate::Vec3;

/// Periodic box: which axes are periodic and their lengths.
#[derive(Debug, Clone, Copy)]
pub struct Periodicity {
    /// Lower corner of the domain [m].
    pub lo: Vec3,
    /// Domain length per axis [m].
    pub len: Vec3,
    /// Periodic axes.
    pub axes: [bool; 3],
}

impl Periodicity {
    /// Shortest separation `a - b` under the periodic images.
    #[inline]
    pub fn separation(&self, a: &Vec3, b: &Vec3) -> Vec3 {
        let mut d = a - b;
        for k in 0..3 {
            if self.axes[k] {
                // Both points lie in the box, so |d| < L: one shift at most.
                let l = self.len[k];
                if d[k] > 0.5 * l {
                    d[k] -= l;
                } else if d[k] < -0.5 * l {
                    d[k] += l;
                }
            }
        }
        d
    }

    /// Map `x` into the primary box along the periodic axes.
    #[inline]
    pub fn wrap(&self, x: &mut Vec3) {
        for k in 0..3 {
            if self.axes[k] {
                let s = ((x[k] - self.lo[k]) / self.len[k]).floor();
                x[k] -= s * self.len[k];
                // Round-off can leave x exactly at the upper bound.
                if x[k] >= self.lo[k] + self.len[k] {
                    x[k] = self.lo[k];
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_maps_into_the_box() {
        let per = Periodicity { lo: Vec3::zeros(), len: Vec3::new(1.0, 1.0, 2.0), axes: [false, false, true] };
        let mut x = Vec3::new(5.0, 0.5, -0.5);
        per.wrap(&mut x);
        assert_eq!(x, Vec3::new(5.0, 0.5, 1.5));
    }
}
