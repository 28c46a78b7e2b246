//! Frequency-domain steady unbalance response of the uncracked rotor linearized at its gravity
//! operating point: (K − Ω²M + iΩC) X = F, the independent check of the time integration.

use crate::error::{Error, Result};
use crate::model::assembly::{Assembly, LinearSystem};
use crate::model::dof::{index, UY, UZ};
use crate::model::statics::StaticState;
use crate::model::Rotor;
use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;

/// Complex amplitudes X (x(t) = Re(X e^{iΩt}), t = 0 at shaft angle 0) of every DOF.
pub fn unbalance_response(rotor: &Rotor, asm: &Assembly, st: &StaticState) -> Result<DVector<Complex64>> {
    let w = rotor.spec.speed;
    let sys = LinearSystem::new(rotor, asm, w, &st.ambs);
    let n = rotor.n_dof();
    let a = DMatrix::from_fn(n, n, |i, j| Complex64::new(sys.k[(i, j)] - w * w * sys.m[(i, j)], w * sys.c[(i, j)]));
    let mut f = DVector::from_element(n, Complex64::new(0.0, 0.0));
    for d in &rotor.spec.discs {
        // f_y = −mεΩ² sin(Ωt + β) = Re(i mεΩ² e^{iβ} e^{iΩt}), f_z = Re(mεΩ² e^{iβ} e^{iΩt}).
        let amp = Complex64::from_polar(d.mass * d.eccentricity * w * w, d.eccentricity_angle);
        f[index(d.node, UY)] += Complex64::i() * amp;
        f[index(d.node, UZ)] += amp;
    }
    a.lu().solve(&f).ok_or_else(|| Error::Numerical("singular dynamic stiffness".into()))
}
