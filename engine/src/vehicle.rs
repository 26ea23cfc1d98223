//! Draganfly X-pro physical constants (paper section 2.1-2.2).

/// Physical parameters of the vehicle and its actuators.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Vehicle {
    /// Mass m (kg), eq. 14.
    pub mass: f64,
    /// Gravitational field g (N/kg), section 2.
    pub g: f64,
    /// Roll inertia I_x (kg m^2), eq. 14.
    pub ix: f64,
    /// Pitch inertia I_y (kg m^2), eq. 15.
    pub iy: f64,
    /// Yaw inertia I_z (kg m^2), eq. 15.
    pub iz: f64,
    /// Thrust coefficient k_f (N/V^2), eq. 16.
    pub kf: f64,
    /// Torque coefficient k_tau (N m/V^2), eq. 17.
    pub ktau: f64,
    /// Moment arm l (m), eq. 19.
    pub arm: f64,
    /// Maximum rotor voltage (V), section 2.1: the battery voltage.
    pub v_max: f64,
}

impl Vehicle {
    /// The Draganfly X-pro of the paper.
    pub const DRAGANFLY_X_PRO: Vehicle = Vehicle {
        mass: 2.356,
        g: 9.81,
        ix: 0.1676,
        iy: 0.1676,
        iz: 0.29743,
        kf: 0.11,
        ktau: 0.052,
        arm: 0.5,
        v_max: 14.8,
    };

    /// Upper bound of each commanded squared voltage, `v_max^2` (V^2).
    pub fn u_max(&self) -> f64 {
        self.v_max * self.v_max
    }

    /// Squared hover voltage `v_h^2 = m g / (4 k_f)` (eqs. 48-49), in V^2.
    pub fn hover_squared_voltage(&self) -> f64 {
        self.mass * self.g / (4.0 * self.kf)
    }

    /// Hover voltage `v_h` (eq. 49), in V.
    ///
    /// ```
    /// let vh = quad_engine::Vehicle::DRAGANFLY_X_PRO.hover_voltage();
    /// assert!((vh - 7.2477).abs() < 1e-4);
    /// ```
    pub fn hover_voltage(&self) -> f64 {
        self.hover_squared_voltage().sqrt()
    }

    /// The smallest rotor fault fraction at which the faulty rotor can still carry its hover
    /// share at full voltage: `(v_h / v_max)^2` (section 5). No controller can hover below it.
    pub fn physical_delta_limit(&self) -> f64 {
        self.hover_squared_voltage() / self.u_max()
    }
}

impl Default for Vehicle {
    fn default() -> Self {
        Self::DRAGANFLY_X_PRO
    }
}
