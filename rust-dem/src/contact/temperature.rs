//! Cohesion and friction that follow the temperature (physics.md section
//! 3): gamma(T) = a + b T and mu(T) = a + b T between particles; wall
//! adhesion stays at c_r gamma(T_0), wall friction is c_r mu(T).

use super::ContactLaws;
use crate::config::TemperatureProps;

impl ContactLaws {
    /// Set cohesion and friction for the temperature of time `time` [s];
    /// `c_r` is the wall ratio of the settings.
    pub fn apply_temperature(&mut self, tp: &TemperatureProps, time: f64, c_r: f64) {
        let temp = tp.at(time);
        if let Some((a, b)) = tp.cohesion {
            self.pair.cohesion.energy = (a + b * temp).max(0.0);
            self.wall.cohesion.energy = (c_r * (a + b * tp.table[0].1)).max(0.0);
        }
        if let Some((a, b)) = tp.friction {
            self.pair.tangential.friction = (a + b * temp).max(0.0);
            self.wall.tangential.friction = (c_r * (a + b * temp)).max(0.0);
        }
    }
}
