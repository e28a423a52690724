//! The Magic Formula tire option: the normalized forces F0 (the estimator's `F = μ·F0`) from a
//! `.tir` file's MF 5.2 / PAC2002 coefficients, beside the paper's Dugoff model
//! (docs/method.md#magic-formula-option).
//!
//! Per wheel, with load F_z, F_z0 = FNOMIN·LFZO, df_z = (F_z − F_z0)/F_z0, slip κ and
//! tan α (the MF 5.2 α*), zero camber, no turn slip, nominal pressure:
//!
//! ```text
//! pure slip    F_x0 = D_x sin(C_x atan(B_x κ − E_x (B_x κ − atan B_x κ)))
//!              D_x = (PDX1 + PDX2 df_z) F_z,  C_x = PCX1·LCX,
//!              K_x = F_z (PKX1 + PKX2 df_z) e^(PKX3 df_z)·LKX,  B_x = K_x/(C_x D_x),
//!              E_x = (PEX1 + PEX2 df_z + PEX3 df_z²)(1 − PEX4 sgn κ)·LEX
//!              F_y0 likewise in tan α, D_y = (PDY1 + PDY2 df_z) F_z, C_y = PCY1·LCY,
//!              K_y = PKY1 F_z0 sin(PKY4 atan(F_z/(PKY2 F_z0)))·LKY,  E_y = (PEY1 + PEY2 df_z)·LEY
//! combined     F_x = G_xα F_x0,  G_xα = cos(RCX1 atan(B_xα tan α − E_xα(B_xα tan α − atan B_xα tan α)))
//!              B_xα = RBX1 cos(atan(RBX2 κ))·LXAL,  E_xα = REX1 + REX2 df_z
//!              F_y = G_yκ F_y0,  G_yκ = cos(RCY1 atan(B_yκ κ − E_yκ(B_yκ κ − atan B_yκ κ)))
//!              B_yκ = RBY1 cos(atan(RBY2 tan α))·LYKA,  E_yκ = REY1 + REY2 df_z
//! ```
//!
//! Friction: F0 is the force at the file's own friction with LMUX = LMUY = 1; the road's μ
//! replaces those scalings (F = μ F0). Ignored keys: camber, pressure, turn slip and
//! aligning/overturning/rolling moments; the shifts at zero slip (PHX*, PVX*, PHY*, PVY*,
//! RHX1, RHY*, RVY*, RBY3) and PEY3, which make the curves asymmetric, where the
//! estimator's slip angles carry no offset. Sign convention: files in the ISO convention
//! (PKY1 < 0, often PDY1 < 0) and in the adapted one read alike; F_y has the sign of tan α.

use super::force::{TireForce, MAX_SLIP_RATIO};
use super::magic_shape::ShapeTable;
use super::tir::{in_range, TirError, TirFile};
use super::trig;

/// Loads up to this multiple of FNOMIN must keep positive friction and stiffness: a cornering
/// car's outer wheels carry up to about twice their static load.
const LOAD_CHECK_FACTOR: f64 = 2.0;

/// The Magic Formula coefficients the normalized model needs, with the file's scalings
/// folded in.
#[derive(Clone, Debug, PartialEq)]
pub struct MagicFormula {
    fz0: f64,
    c_x: f64,
    pdx: [f64; 2],
    pex: [f64; 4],
    pkx: [f64; 3],
    c_y: f64,
    pdy: [f64; 2],
    pey: [f64; 2],
    /// |PKY1|·LKY, PKY2, PKY4.
    pky: [f64; 3],
    rbx: [f64; 2],
    rcx1: f64,
    rex: [f64; 2],
    rby: [f64; 2],
    rcy1: f64,
    rey: [f64; 2],
    /// The pure-slip shapes g(u) = sin(C atan(u − E(u − atan u))) tabulated, where E does
    /// not depend on the load (F_x driving and braking, F_y); `None`: evaluate the formula.
    shape_x: Option<[ShapeTable; 2]>,
    shape_y: Option<ShapeTable>,
}

/// Sections of a `.tir` file the model reads.
const MODEL: &str = "MODEL";
const VERTICAL: &str = "VERTICAL";
const SCALING: &str = "SCALING_COEFFICIENTS";
const LONG: &str = "LONGITUDINAL_COEFFICIENTS";
const LAT: &str = "LATERAL_COEFFICIENTS";

impl MagicFormula {
    /// Parses `.tir` text; see [`MagicFormula::from_tir`].
    pub fn from_tir_text(text: &str) -> Result<MagicFormula, TirError> {
        Self::from_tir(&TirFile::parse(text)?)
    }

    /// Reads and checks the coefficients. Required: FITTYP, FNOMIN, PCX1, PDX1, PEX1, PKX1,
    /// RBX1, RBX2, RCX1, PCY1, PDY1, PEY1, PKY1, PKY2, RBY1, RBY2, RCY1. Optional (0 when
    /// absent): PDX2, PEX2–4, PKX2, PKX3, PDY2, PEY2, REX1, REX2, REY1, REY2; PKY4 (2, the
    /// MF 5.2 value); the scalings LFZO, LCX, LEX, LKX, LCY, LEY, LKY, LXAL, LYKA (1).
    pub fn from_tir(f: &TirFile) -> Result<MagicFormula, TirError> {
        let fittyp = f.required(MODEL, "FITTYP")?;
        if ![6.0, 21.0, 61.0, 62.0].contains(&fittyp) {
            return Err(TirError::UnknownFittyp(fittyp));
        }
        let scale = |key: &str| -> Result<f64, TirError> {
            in_range(key, f.or(SCALING, key, 1.0)?, 0.0, 10.0)
        };
        let fnomin = in_range("FNOMIN", f.required(VERTICAL, "FNOMIN")?, 100.0, 1.0e5)?;
        let fz0 = fnomin * in_range("LFZO", f.or(SCALING, "LFZO", 1.0)?, 0.1, 10.0)?;
        let opt = |s: &str, k: &str| f.or(s, k, 0.0);
        let req = |s: &str, k: &str| f.required(s, k);

        let c_x = in_range("PCX1*LCX", req(LONG, "PCX1")? * scale("LCX")?, 0.1, 2.0)?;
        let pdx = [req(LONG, "PDX1")?, opt(LONG, "PDX2")?];
        let lex = scale("LEX")?;
        let pex = [
            req(LONG, "PEX1")? * lex,
            opt(LONG, "PEX2")? * lex,
            opt(LONG, "PEX3")? * lex,
            opt(LONG, "PEX4")?,
        ];
        let pkx = [
            req(LONG, "PKX1")? * scale("LKX")?,
            opt(LONG, "PKX2")?,
            opt(LONG, "PKX3")?,
        ];
        let c_y = in_range("PCY1*LCY", req(LAT, "PCY1")? * scale("LCY")?, 0.1, 2.0)?;
        let pdy = [req(LAT, "PDY1")?, opt(LAT, "PDY2")?];
        let ley = scale("LEY")?;
        let pey = [req(LAT, "PEY1")? * ley, opt(LAT, "PEY2")? * ley];
        let pky = [
            req(LAT, "PKY1")?.abs() * scale("LKY")?,
            in_range("PKY2", req(LAT, "PKY2")?, 0.01, 100.0)?,
            in_range("PKY4", f.or(LAT, "PKY4", 2.0)?, 0.1, 10.0)?,
        ];
        let rbx = [
            in_range("RBX1*LXAL", req(LONG, "RBX1")? * scale("LXAL")?, 0.0, 1.0e3)?,
            req(LONG, "RBX2")?,
        ];
        let rby = [
            in_range("RBY1*LYKA", req(LAT, "RBY1")? * scale("LYKA")?, 0.0, 1.0e3)?,
            req(LAT, "RBY2")?,
        ];
        let mut mf = MagicFormula {
            fz0,
            c_x,
            pdx,
            pex,
            pkx,
            c_y,
            pdy,
            pey,
            pky,
            rbx,
            rcx1: in_range("RCX1", req(LONG, "RCX1")?, 0.0, 2.0)?,
            rex: [opt(LONG, "REX1")?, opt(LONG, "REX2")?],
            rby,
            rcy1: in_range("RCY1", req(LAT, "RCY1")?, 0.0, 2.0)?,
            rey: [opt(LAT, "REY1")?, opt(LAT, "REY2")?],
            shape_x: None,
            shape_y: None,
        };
        mf.check()?;
        if mf.pex[1] == 0.0 && mf.pex[2] == 0.0 {
            if let (Some(drive), Some(brake)) = (
                ShapeTable::new(mf.c_x, mf.e_x(0.0, 1.0)),
                ShapeTable::new(mf.c_x, mf.e_x(0.0, -1.0)),
            ) {
                mf.shape_x = Some([drive, brake]);
            }
        }
        if mf.pey[1] == 0.0 {
            mf.shape_y = ShapeTable::new(mf.c_y, mf.e_y(0.0));
        }
        Ok(mf)
    }

    /// Physical ranges at FNOMIN (the same stiffness ranges as the Dugoff parameters) and
    /// positive friction and stiffness up to [`LOAD_CHECK_FACTOR`]·FNOMIN.
    fn check(&self) -> Result<(), TirError> {
        let fz0 = self.fz0;
        in_range("friction PDX1 at FNOMIN", self.mu_x(0.0), 0.1, 3.0)?;
        in_range("friction PDY1 at FNOMIN", self.mu_y(0.0), 0.1, 3.0)?;
        in_range(
            "PKX1*FNOMIN (longitudinal stiffness)",
            self.k_x(fz0, 0.0),
            1.0e3,
            1.0e9,
        )?;
        in_range("cornering stiffness at FNOMIN", self.k_y(fz0), 1.0e3, 1.0e7)?;
        for (what, e) in [
            (
                "PEX1 (E_x at FNOMIN, driving)",
                self.pex[0] * (1.0 - self.pex[3]),
            ),
            (
                "PEX1 (E_x at FNOMIN, braking)",
                self.pex[0] * (1.0 + self.pex[3]),
            ),
            ("PEY1 (E_y at FNOMIN)", self.pey[0]),
            ("REX1 (E_xalpha at FNOMIN)", self.rex[0]),
            ("REY1 (E_ykappa at FNOMIN)", self.rey[0]),
        ] {
            in_range(what, e, -1.0e3, 1.0)?;
        }
        let dfz = LOAD_CHECK_FACTOR - 1.0;
        let fz = LOAD_CHECK_FACTOR * fz0;
        in_range(
            "friction at 2 FNOMIN (PDX1 + PDX2)",
            self.mu_x(dfz),
            1.0e-3,
            10.0,
        )?;
        in_range(
            "friction at 2 FNOMIN (PDY1 + PDY2)",
            self.mu_y(dfz),
            1.0e-3,
            10.0,
        )?;
        in_range(
            "longitudinal stiffness at 2 FNOMIN",
            self.k_x(fz, dfz),
            1.0,
            1.0e10,
        )?;
        Ok(())
    }

    fn mu_x(&self, dfz: f64) -> f64 {
        self.pdx[0].signum() * (self.pdx[0] + self.pdx[1] * dfz)
    }

    fn mu_y(&self, dfz: f64) -> f64 {
        self.pdy[0].signum() * (self.pdy[0] + self.pdy[1] * dfz)
    }

    fn k_x(&self, fz: f64, dfz: f64) -> f64 {
        fz * (self.pkx[0] + self.pkx[1] * dfz) * (self.pkx[2] * dfz).exp()
    }

    fn k_y(&self, fz: f64) -> f64 {
        let [k1, k2, k4] = self.pky;
        let u = fz / (k2 * self.fz0);
        // MF 5.2's PKY4 = 2: sin(2 atan u) = 2u/(1 + u²) without the trigonometry.
        let shape = if k4 == 2.0 {
            2.0 * u / (1.0 + u * u)
        } else {
            trig::sin(k4 * trig::atan(u))
        };
        k1 * self.fz0 * shape
    }

    fn e_x(&self, dfz: f64, sign: f64) -> f64 {
        let [e1, e2, e3, e4] = self.pex;
        ((e1 + e2 * dfz + e3 * dfz * dfz) * (1.0 - e4 * sign)).min(1.0)
    }

    fn e_y(&self, dfz: f64) -> f64 {
        (self.pey[0] + self.pey[1] * dfz).min(1.0)
    }

    /// Cornering stiffness dF_y/dα at α = 0 and load `fz` [N/rad].
    pub fn cornering_stiffness(&self, fz: f64) -> f64 {
        self.k_y(fz.max(0.0))
    }

    /// The nominal load F_z0 = FNOMIN·LFZO [N].
    pub fn nominal_load(&self) -> f64 {
        self.fz0
    }

    /// Everything of one wheel that depends on its load and slip angle only, so that
    /// several slip ratios at the same load (the 3-point rule of `vehicle`) share it.
    #[inline]
    pub fn at(&self, fz: f64, alpha: f64) -> WheelCurve<'_> {
        let fz = fz.max(0.0);
        let dfz = (fz - self.fz0) / self.fz0;
        let tan_a = alpha.tan();
        let d_y = self.mu_y(dfz).max(0.0) * fz;
        let k_y = self.k_y(fz);
        let fy0 = match &self.shape_y {
            Some(g) if d_y > 0.0 && k_y > 0.0 => d_y * g.eval(k_y / (self.c_y * d_y) * tan_a),
            _ => magic(k_y, self.c_y, d_y, self.e_y(dfz), tan_a),
        };
        let b_yk = self.rby[0] / (1.0 + (self.rby[1] * tan_a).powi(2)).sqrt();
        let d_x = self.mu_x(dfz).max(0.0) * fz;
        let k_x = self.k_x(fz, dfz).max(0.0);
        WheelCurve {
            shape_x: self.shape_x.as_ref(),
            d_x,
            c_x: self.c_x,
            b_x: if d_x > 0.0 {
                k_x / (self.c_x * d_x)
            } else {
                0.0
            },
            e_drive: self.e_x(dfz, 1.0),
            e_brake: self.e_x(dfz, -1.0),
            fy0,
            tan_a,
            rbx: self.rbx,
            c_xa: self.rcx1,
            e_xa: (self.rex[0] + self.rex[1] * dfz).min(1.0),
            b_yk,
            c_yk: self.rcy1,
            e_yk: (self.rey[0] + self.rey[1] * dfz).min(1.0),
        }
    }

    /// F0 at load `fz` [N], slip ratio `lambda` (the estimator's λ, see
    /// [`WheelCurve::force`]) and slip angle `alpha` [rad].
    pub fn normalized(&self, fz: f64, lambda: f64, alpha: f64) -> TireForce {
        self.at(fz, alpha).force(lambda)
    }
}

/// One wheel's Magic Formula curves at a fixed load and slip angle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WheelCurve<'a> {
    shape_x: Option<&'a [ShapeTable; 2]>,
    d_x: f64,
    c_x: f64,
    /// B_x = K_x/(C_x D_x), 0 without load.
    b_x: f64,
    e_drive: f64,
    e_brake: f64,
    fy0: f64,
    tan_a: f64,
    rbx: [f64; 2],
    c_xa: f64,
    e_xa: f64,
    b_yk: f64,
    c_yk: f64,
    e_yk: f64,
}

impl WheelCurve<'_> {
    /// F0 at the estimator's slip ratio λ = (ωR − v)/max(ωR, v), converted to the MF's
    /// κ = (ωR − v)/v: κ = λ/(1 − λ) when driving, λ when braking.
    #[inline]
    pub fn force(&self, lambda: f64) -> TireForce {
        let lambda = lambda.clamp(-MAX_SLIP_RATIO, MAX_SLIP_RATIO);
        let kappa = if lambda > 0.0 {
            lambda / (1.0 - lambda)
        } else {
            lambda
        };
        let drive = kappa >= 0.0;
        let fx0 = match self.shape_x {
            Some(g) => self.d_x * g[if drive { 0 } else { 1 }].eval(self.b_x * kappa),
            None => {
                let e_x = if drive { self.e_drive } else { self.e_brake };
                self.d_x * trig::sin(self.c_x * trig::atan(shaped(self.b_x * kappa, e_x)))
            }
        };
        let b_xa = self.rbx[0] / (1.0 + (self.rbx[1] * kappa).powi(2)).sqrt();
        TireForce {
            fx: fx0 * weight(b_xa, self.c_xa, self.e_xa, self.tan_a),
            fy: self.fy0 * weight(self.b_yk, self.c_yk, self.e_yk, kappa),
        }
    }
}

/// B x − E (B x − atan B x), the Magic Formula's curvature-shaped slip (`bx` = B x).
#[inline(always)]
fn shaped(bx: f64, e: f64) -> f64 {
    if e == 0.0 {
        bx
    } else {
        bx - e * (bx - trig::atan(bx))
    }
}

/// D sin(C atan(B x − E (B x − atan B x))) with B = K/(C D): slope K at x = 0. Zero when
/// D or K vanish (no load).
#[inline(always)]
fn magic(k: f64, c: f64, d: f64, e: f64, x: f64) -> f64 {
    if d <= 0.0 || k <= 0.0 {
        return 0.0;
    }
    d * trig::sin(c * trig::atan(shaped(k / (c * d) * x, e)))
}

/// The combined-slip weighting cos(C atan(B x − E (B x − atan B x))), kept ≥ 0: with C > 1
/// the cosine turns negative at large x, which would reverse the force.
#[inline(always)]
fn weight(b: f64, c: f64, e: f64, x: f64) -> f64 {
    let y = shaped(b * x, e);
    if c == 1.0 {
        // cos(atan y) = 1/√(1 + y²).
        return 1.0 / (1.0 + y * y).sqrt();
    }
    trig::cos(c * trig::atan(y)).max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A PAC2002-style file in the ISO sign convention (negative PKY1, PDY1) with load
    /// dependence in every pure-slip term.
    const TIR: &str = "\
[MODEL]
FITTYP = 6
[VERTICAL]
FNOMIN = 4000
[SCALING_COEFFICIENTS]
LFZO = 1
[LONGITUDINAL_COEFFICIENTS]
PCX1 = 1.6
PDX1 = 1.1
PDX2 = -0.1
PEX1 = 0.2
PEX2 = 0.1
PEX4 = 0.2
PKX1 = 20
PKX2 = 2
PKX3 = 0.3
RBX1 = 12
RBX2 = -10
RCX1 = 1.0
[LATERAL_COEFFICIENTS]
PCY1 = 1.3
PDY1 = -0.9
PDY2 = 0.1
PEY1 = -0.8
PEY2 = -0.2
PKY1 = -18
PKY2 = 1.8
RBY1 = 7
RBY2 = 5
RCY1 = 1.05
";

    fn mf() -> MagicFormula {
        MagicFormula::from_tir_text(TIR).unwrap()
    }

    fn with(key: &str, value: &str) -> String {
        TIR.lines()
            .map(|l| {
                if l.split('=').next().unwrap().trim() == key {
                    format!("{key} = {value}")
                } else {
                    l.to_string()
                }
            })
            .collect::<Vec<_>>()
            .join("\n")
    }

    #[test]
    fn slopes_at_zero_slip_are_the_files_stiffnesses() {
        // Central differences at 1e-7 agree with K to 1e-6 relative (the MF is smooth).
        let m = mf();
        for fz in [2000.0, 4000.0, 7000.0] {
            let dfz: f64 = (fz - 4000.0) / 4000.0;
            let k_x = fz * (20.0 + 2.0 * dfz) * (0.3 * dfz).exp();
            let k_y = 18.0 * 4000.0 * (2.0 * (fz / (1.8 * 4000.0)).atan()).sin();
            let h = 1e-7;
            let sx = (m.normalized(fz, h, 0.0).fx - m.normalized(fz, -h, 0.0).fx) / (2.0 * h);
            let sy = (m.normalized(fz, 0.0, h).fy - m.normalized(fz, 0.0, -h).fy) / (2.0 * h);
            assert!((sx / k_x - 1.0).abs() < 1e-6, "fz {fz}: {sx} vs {k_x}");
            assert!((sy / k_y - 1.0).abs() < 1e-6, "fz {fz}: {sy} vs {k_y}");
            assert!((m.cornering_stiffness(fz) / k_y - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn peaks_are_the_files_friction_with_load_dependence() {
        // sin(C atan(...)) peaks at exactly D; scan finely enough to be within 1e-4 of it.
        let m = mf();
        for fz in [2000.0, 4000.0, 6000.0] {
            let dfz = (fz - 4000.0) / 4000.0;
            let peak_y = (1..4000)
                .map(|i| m.normalized(fz, 0.0, i as f64 * 1e-4).fy)
                .fold(0.0, f64::max);
            let peak_x = (1..4000)
                .map(|i| m.normalized(fz, i as f64 * 1e-4, 0.0).fx)
                .fold(0.0, f64::max);
            let (mu_y, mu_x) = (0.9 - 0.1 * dfz, 1.1 - 0.1 * dfz);
            assert!((peak_y / (mu_y * fz) - 1.0).abs() < 1e-4, "{peak_y}");
            assert!((peak_x / (mu_x * fz) - 1.0).abs() < 1e-4, "{peak_x}");
        }
    }

    #[test]
    fn reference_values_by_hand() {
        // F_y0 at 4 kN (df_z = 0), α = 3°, against the formula written out once more.
        let m = mf();
        let (c, d, e) = (1.3, 0.9 * 4000.0, -0.8_f64);
        let k = 18.0 * 4000.0 * (2.0 * (1.0_f64 / 1.8).atan()).sin();
        let x = 3.0_f64.to_radians().tan() * k / (c * d);
        let expect = d * (c * (x - e * (x - x.atan())).atan()).sin();
        let got = m.normalized(4000.0, 0.0, 3.0_f64.to_radians()).fy;
        assert!((got - expect).abs() < 1e-9 * expect, "{got} vs {expect}");
        // Braking uses E_x (1 + PEX4), driving E_x (1 − PEX4): the curves differ.
        let drive = m.normalized(4000.0, 0.1 / 1.1, 0.0).fx; // κ = +0.1
        let brake = m.normalized(4000.0, -0.1, 0.0).fx; // κ = −0.1
        assert!((drive + brake).abs() > 1.0, "{drive} {brake}");
    }

    #[test]
    fn combined_slip_reduces_each_force_and_keeps_signs() {
        let m = mf();
        let a = 4.0_f64.to_radians();
        let pure_y = m.normalized(4000.0, 0.0, a).fy;
        let pure_x = m.normalized(4000.0, 0.05, 0.0).fx;
        let both = m.normalized(4000.0, 0.05, a);
        assert!(both.fy > 0.0 && both.fy < pure_y, "{both:?} {pure_y}");
        assert!(both.fx > 0.0 && both.fx < pure_x, "{both:?} {pure_x}");
        // Odd in α, and braking force is negative.
        let neg = m.normalized(4000.0, 0.05, -a);
        assert_eq!(neg.fy, -both.fy);
        assert_eq!(neg.fx, both.fx);
        assert!(m.normalized(4000.0, -0.05, a).fx < 0.0);
    }

    #[test]
    fn both_sign_conventions_read_alike() {
        let flipped = with("PKY1", "18");
        let flipped = flipped
            .replace("PDY1 = -0.9", "PDY1 = 0.9")
            .replace("PDY2 = 0.1", "PDY2 = -0.1");
        let a = MagicFormula::from_tir_text(&flipped).unwrap();
        for (fz, l, al) in [(3000.0, 0.01, 0.05), (5000.0, -0.02, -0.1)] {
            assert_eq!(a.normalized(fz, l, al), mf().normalized(fz, l, al));
        }
    }

    #[test]
    fn no_load_no_force_and_finite_everywhere() {
        let m = mf();
        assert_eq!(m.normalized(0.0, 0.1, 0.1), TireForce { fx: 0.0, fy: 0.0 });
        assert_eq!(m.normalized(-5.0, 0.1, 0.1), TireForce { fx: 0.0, fy: 0.0 });
        for l in [-1.0, -0.95, 0.0, 0.5, 0.95, 1.0, 10.0] {
            for a in [-1.5, -0.3, 0.0, 0.3, 1.5] {
                let f = m.normalized(9000.0, l, a);
                assert!(f.fx.is_finite() && f.fy.is_finite(), "{l} {a}: {f:?}");
                assert!(f.fx.abs() <= 1.1 * 9000.0 && f.fy.abs() <= 1.0 * 9000.0);
            }
        }
    }

    #[test]
    fn each_defect_in_a_file_is_named() {
        let cases = [
            (with("FITTYP", "5"), "FITTYP = 5"),
            (with("FNOMIN", "20"), "FNOMIN = 20"),
            (with("PKY1", "-0.001"), "cornering stiffness"),
            (with("PKX1", "1e7"), "PKX1*FNOMIN"),
            (
                with("PCY1", "x1.3"),
                "PCY1 = \"x1.3\" is not a finite number",
            ),
            (with("PDX1", "0"), "friction PDX1"),
            (with("PDY2", "0.95"), "friction at 2 FNOMIN (PDY1 + PDY2)"),
            (with("PEY1", "1.5"), "PEY1"),
            (with("PCX1", "3"), "PCX1*LCX"),
            (with("PKY2", "0"), "PKY2 = 0"),
            (
                TIR.replace("RBY2 = 5\n", ""),
                "missing key RBY2 in section [LATERAL_COEFFICIENTS]",
            ),
            (
                TIR.replace("FNOMIN = 4000\n", ""),
                "missing key FNOMIN in section [VERTICAL]",
            ),
            (
                TIR.replace("[MODEL]\n", ""),
                "missing key FITTYP in section [MODEL]",
            ),
        ];
        for (text, reason) in cases {
            let e = MagicFormula::from_tir_text(&text).unwrap_err().to_string();
            assert!(e.contains(reason), "want \"{reason}\", got \"{e}\"");
        }
    }
}
