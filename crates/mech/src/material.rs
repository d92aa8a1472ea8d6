//! Isotropic linear elastic material.

use crate::MechError;

/// Isotropic elastic solid: density ρ (kg/m³), Young's modulus E (Pa), Poisson's ratio ν.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    pub density: f64,
    pub young: f64,
    pub poisson: f64,
}

impl Material {
    /// Checks ρ > 0, E > 0 and −1 < ν < 0.5 (the range where the strain energy is positive).
    pub fn new(density: f64, young: f64, poisson: f64) -> Result<Material, MechError> {
        if !(density > 0.0 && density.is_finite()) {
            return Err(MechError::Material(format!(
                "density must be > 0 kg/m³, got {density}"
            )));
        }
        if !(young > 0.0 && young.is_finite()) {
            return Err(MechError::Material(format!(
                "Young's modulus must be > 0 Pa, got {young}"
            )));
        }
        if !(poisson > -1.0 && poisson < 0.5) {
            return Err(MechError::Material(format!(
                "Poisson's ratio must be within (-1, 0.5), got {poisson}"
            )));
        }
        Ok(Material {
            density,
            young,
            poisson,
        })
    }

    /// Lamé's first parameter λ = Eν/((1+ν)(1−2ν)) (Pa).
    pub fn lambda(&self) -> f64 {
        self.young * self.poisson / ((1.0 + self.poisson) * (1.0 - 2.0 * self.poisson))
    }

    /// Shear modulus G = E/(2(1+ν)) (Pa).
    pub fn shear(&self) -> f64 {
        self.young / (2.0 * (1.0 + self.poisson))
    }

    /// P-wave modulus λ + 2G (Pa).
    pub fn p_modulus(&self) -> f64 {
        self.lambda() + 2.0 * self.shear()
    }

    /// P-wave speed c_p = √((λ+2G)/ρ) (m/s).
    pub fn p_wave_speed(&self) -> f64 {
        (self.p_modulus() / self.density).sqrt()
    }

    /// S-wave speed c_s = √(G/ρ) (m/s).
    pub fn s_wave_speed(&self) -> f64 {
        (self.shear() / self.density).sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_values_are_refused_with_the_allowed_range() {
        assert!(
            Material::new(0.0, 1e9, 0.2)
                .unwrap_err()
                .to_string()
                .contains("density must be > 0")
        );
        assert!(
            Material::new(1.0, -1e9, 0.2)
                .unwrap_err()
                .to_string()
                .contains("Young's modulus must be > 0")
        );
        assert!(
            Material::new(1.0, 1e9, 0.5)
                .unwrap_err()
                .to_string()
                .contains("(-1, 0.5)")
        );
        assert!(
            Material::new(1.0, 1e9, -1.0)
                .unwrap_err()
                .to_string()
                .contains("(-1, 0.5)")
        );
    }

    #[test]
    fn wave_speed_matches_lame_form() {
        let m = Material::new(2500.0, 25e9, 0.25).unwrap();
        // ν = 1/4 gives λ = G, so c_p = √(3G/ρ) = √3 c_s.
        assert!((m.lambda() - m.shear()).abs() < 1e-3);
        assert!((m.p_wave_speed() / m.s_wave_speed() - 3f64.sqrt()).abs() < 1e-12);
    }
}
