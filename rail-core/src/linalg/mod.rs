//! Numerical linear algebra, quadrature and the FFT that the analyses share.

pub mod eigen;
pub mod fft;
pub mod quadrature;
pub mod trig;
