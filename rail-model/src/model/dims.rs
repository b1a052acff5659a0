//! Dimension inference over expressions, and the dimension each role of a
//! model file needs (mass, inertia, position, spring and damper rates,
//! contact forces). The rules are in `docs/model-format.md`, "Units".
//!
//! A number written inside an expression has no dimension of its own: the
//! shipped files write `2*1000*g/0.01799` (2 springs x 1000 kg x g / 17.99
//! mm) and `(31000 - 4*m_w)/16*g`, numbers that are SI quantities. So
//!
//! - a number in a sum takes the dimension of the other terms;
//! - a number in a product is taken as a pure number (a count, a sign, a
//!   half), and the result is marked [`Dim::Loose`]: probably right, but a
//!   number may carry a dimension;
//! - a number alone, or a parameter without a `unit` whose expression gives
//!   no dimension, is [`Dim::Unknown`], and nothing is checked against it.
//!
//! Checks: two [`Dim::Exact`] terms of a sum must agree; a parameter's
//! `unit` must match an exact inferred dimension (a loose one yields to the
//! unit, which is the author's statement); a role checks exact and loose
//! dimensions alike (its numbers are counts: `2*k_py`, `-2*f22*dy/v`).

use crate::symbolic::functions::DimRule;
use crate::symbolic::{Expr, Func, MAX_DEPTH};
use crate::units::Dimension;

/// What is known about the dimension of an expression.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Dim {
    /// Determined by parameters with units alone.
    Exact(Dimension),
    /// Determined if the numbers in products are pure numbers.
    Loose(Dimension),
    /// Not determined (numbers alone, or parameters without a unit).
    Unknown,
}

impl Dim {
    pub(crate) fn known(self) -> Option<Dimension> {
        match self {
            Dim::Exact(d) | Dim::Loose(d) => Some(d),
            Dim::Unknown => None,
        }
    }
    fn map(self, f: impl Fn(Dimension) -> Option<Dimension>) -> Dim {
        match self {
            Dim::Exact(d) => f(d).map_or(Dim::Unknown, Dim::Exact),
            Dim::Loose(d) => f(d).map_or(Dim::Unknown, Dim::Loose),
            Dim::Unknown => Dim::Unknown,
        }
    }
}

/// The dimension of `e`, with `sym` giving each symbol's. An error names
/// the inconsistency (terms of a sum that disagree, a dimensioned argument
/// of `sin`).
pub(crate) fn infer(e: &Expr, sym: &dyn Fn(&str) -> Dim) -> Result<Dim, String> {
    walk(e, sym, 0)
}

fn walk(e: &Expr, sym: &dyn Fn(&str) -> Dim, depth: usize) -> Result<Dim, String> {
    if depth > MAX_DEPTH {
        return Ok(Dim::Unknown);
    }
    let rec = |x: &Expr| walk(x, sym, depth + 1);
    Ok(match e {
        Expr::Num(_) => Dim::Unknown,
        Expr::Sym(s) => sym(s),
        Expr::Add(terms) => {
            let mut exact: Option<(Dimension, &Expr)> = None;
            let mut loose: Option<Dimension> = None;
            let mut loose_agree = true;
            for t in terms {
                if matches!(t, Expr::Num(_)) {
                    continue;
                }
                match rec(t)? {
                    Dim::Exact(d) => match exact {
                        Some((d0, t0)) if d0 != d => {
                            return Err(format!("cannot add '{t0}' of dimension {d0} and '{t}' of dimension {d}"))
                        }
                        _ => exact = Some((d, t)),
                    },
                    Dim::Loose(d) => match loose {
                        Some(d0) if d0 != d => loose_agree = false,
                        _ => loose = Some(d),
                    },
                    Dim::Unknown => {}
                }
            }
            match (exact, loose) {
                (Some((d, _)), _) => Dim::Exact(d),
                (None, Some(d)) if loose_agree => Dim::Loose(d),
                _ => Dim::Unknown,
            }
        }
        Expr::Mul(factors) => {
            let mut d = Dimension::NONE;
            let mut loose = false;
            for f in factors {
                if let Expr::Num(x) = f {
                    // A sign keeps the expression exact.
                    loose |= x.abs() != 1.0;
                    continue;
                }
                match rec(f)? {
                    Dim::Exact(x) => d = d.times(x),
                    Dim::Loose(x) => {
                        d = d.times(x);
                        loose = true
                    }
                    Dim::Unknown => return Ok(Dim::Unknown),
                }
            }
            if loose {
                Dim::Loose(d)
            } else {
                Dim::Exact(d)
            }
        }
        Expr::Pow(b, x) => match x.as_ref() {
            Expr::Num(p) => {
                if matches!(b.as_ref(), Expr::Num(_)) {
                    Dim::Unknown
                } else {
                    rec(b)?.map(|d| d.powf(*p))
                }
            }
            _ => {
                let (bd, xd) = (rec(b)?, rec(x)?);
                if let Dim::Exact(d) = xd {
                    if !d.is_none() {
                        return Err(format!("the power in '{e}' has dimension {d}; a power must be a pure number"));
                    }
                }
                match bd {
                    Dim::Exact(d) if !d.is_none() => {
                        return Err(format!(
                        "'{b}' of dimension {d} is raised to a power that is not a number; only a pure number can be"
                    ))
                    }
                    Dim::Exact(_) => Dim::Exact(Dimension::NONE),
                    _ => Dim::Unknown,
                }
            }
        },
        Expr::Call(f, args) => {
            let dims: Vec<Dim> = args.iter().map(rec).collect::<Result<_, _>>()?;
            call(*f, args, &dims)?
        }
    })
}

/// The dimension of a call of `f` by its rule in the function table
/// ([`crate::symbolic::functions`]).
fn call(f: Func, args: &[Expr], dims: &[Dim]) -> Result<Dim, String> {
    let one = Dim::Exact(Dimension::NONE);
    let first = || dims.first().copied().unwrap_or(Dim::Unknown);
    Ok(match f.spec().dims {
        DimRule::Power(p) => first().map(|d| d.powf(p)),
        DimRule::Same => first(),
        DimRule::Args { args: needs, result } => {
            for ((d, a), (want, what)) in dims.iter().zip(args).zip(needs) {
                if let Dim::Exact(d) = d {
                    if d != want {
                        return Err(format!(
                            "argument '{a}' of {} is {what}, which needs {want}, but it has dimension {d}",
                            f.name()
                        ));
                    }
                }
            }
            Dim::Exact(result)
        }
        DimRule::Number => one,
        DimRule::PureNumber => {
            if let (Some(Dim::Exact(d)), Some(a)) = (dims.first(), args.first()) {
                if !d.is_none() {
                    return Err(format!(
                        "{}('{a}'): the argument has dimension {d}; {} takes a pure number (an angle in rad)",
                        f.name(),
                        f.name()
                    ));
                }
            }
            one
        }
    })
}

/// The dimension a role needs, with its name for messages.
pub(crate) struct Role {
    /// The dimension needed.
    pub(crate) need: Dimension,
    /// What the role is, for messages ("a lateral spring rate").
    pub(crate) what: String,
    /// The unit to name in messages ("N/m", "N m/rad").
    pub(crate) unit: &'static str,
}

impl Role {
    pub(crate) fn new(need: Dimension, what: &str, unit: &'static str) -> Role {
        Role { need, what: what.to_string(), unit }
    }
    pub(crate) fn mass() -> Role {
        Role::new(Dimension::MASS, "a mass", "kg")
    }
    pub(crate) fn inertia() -> Role {
        Role::new(Dimension::INERTIA, "a moment of inertia", "kg m^2")
    }
    pub(crate) fn position() -> Role {
        Role::new(Dimension::LENGTH, "a position", "m")
    }
    pub(crate) fn count() -> Role {
        Role::new(Dimension::NONE, "a count", "a pure number")
    }

    /// The rate of a spring (`spring`) or damper along or about `direction`.
    pub(crate) fn rate(spring: bool, direction: super::DofKind) -> Role {
        let w = direction.word();
        match (spring, direction.is_rotation()) {
            (true, false) => Role::new(Dimension::STIFFNESS, &format!("a {w} spring rate"), "N/m"),
            (true, true) => Role::new(Dimension::MOMENT, &format!("a {w} spring rate"), "N m/rad"),
            (false, false) => Role::new(Dimension::DAMPING, &format!("a {w} damping rate"), "N s/m"),
            (false, true) => Role::new(Dimension::ROTATIONAL_DAMPING, &format!("a {w} damping rate"), "N m s/rad"),
        }
    }

    /// The generalized force on a DOF of `kind`: a force or a moment.
    pub(crate) fn force(kind: super::DofKind) -> Role {
        if kind.is_rotation() {
            Role::new(Dimension::MOMENT, &format!("a {} moment", kind.word()), "N m")
        } else {
            Role::new(Dimension::FORCE, &format!("a {} force", kind.word()), "N")
        }
    }
}

/// The dimension of a contact expression's variable: displacements of
/// translations and the input `u` in m, rotations in rad (1), rates per s.
pub(crate) fn state_dimension(var: &str) -> Dimension {
    let base = var.strip_prefix('d').filter(|b| {
        super::DofKind::ALL.iter().any(|k| k.symbol() == *b) || super::TrackChannel::of_symbol(b).is_some()
    });
    let (name, rate) = match base {
        Some(b) => (b, true),
        None => (var, false),
    };
    let d = if matches!(name, "phi" | "theta" | "psi") { Dimension::NONE } else { Dimension::LENGTH };
    if rate {
        d.per(Dimension::TIME)
    } else {
        d
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::symbolic::parse;

    fn dim_of(src: &str) -> Result<Dim, String> {
        let resolve = |n: &str| {
            Ok(if n == "inf" {
                crate::symbolic::NameKind::Value(Expr::Num(f64::INFINITY))
            } else {
                crate::symbolic::NameKind::Symbol
            })
        };
        let e = parse(src, &resolve).map_err(|e| e.message)?.simplify();
        infer(&e, &|s| match s {
            "m" => Dim::Exact(Dimension::MASS),
            "k" => Dim::Exact(Dimension::STIFFNESS),
            "l" | "r" => Dim::Exact(Dimension::LENGTH),
            "g" => Dim::Exact(Dimension::new(0, 1, -2)),
            "t" => Dim::Exact(Dimension::TIME),
            _ => Dim::Unknown,
        })
    }

    #[test]
    fn propagation() {
        let exact = |s: &str| dim_of(s).ok().and_then(|d| if let Dim::Exact(d) = d { Some(d) } else { None });
        let loose = |s: &str| matches!(dim_of(s), Ok(Dim::Loose(_)));
        assert_eq!(exact("m*g"), Some(Dimension::FORCE));
        assert_eq!(exact("k*l^2"), Some(Dimension::MOMENT));
        assert_eq!(exact("sqrt(k/m)"), Some(Dimension::FREQUENCY));
        assert_eq!(exact("l + r - l"), Some(Dimension::LENGTH));
        assert_eq!(exact("-l"), Some(Dimension::LENGTH), "a sign keeps it exact");
        assert_eq!(exact("r + 0.1"), Some(Dimension::LENGTH), "a number in a sum takes its dimension");
        assert_eq!(exact("sin(l/r)"), Some(Dimension::NONE));
        assert_eq!(exact("kalker_f23(m*g, r, inf, r, 1, 0.3)"), Some(Dimension::MOMENT), "a known result dimension");
        assert!(loose("2*k") && dim_of("2*k").ok().and_then(Dim::known) == Some(Dimension::STIFFNESS));
        assert_eq!(dim_of("2*1000"), Ok(Dim::Unknown));
        assert_eq!(dim_of("m*x"), Ok(Dim::Unknown), "a symbol without a dimension");
        assert_eq!(dim_of("2*k + 3*m"), Ok(Dim::Unknown), "loose terms that disagree: a number carries a unit");
        let e = dim_of("m + l").unwrap_err();
        assert!(e.contains("cannot add") && e.contains("kg") && e.contains("dimension m"), "{e}");
        assert!(dim_of("sin(l)").unwrap_err().contains("pure number"));
        assert!(dim_of("2^l").unwrap_err().contains("power"));
        assert!(dim_of("kalker_f11(m, r, inf, r, 1, 0.3)").unwrap_err().contains("normal load"));
    }

    #[test]
    fn states() {
        assert_eq!(state_dimension("y"), Dimension::LENGTH);
        assert_eq!(state_dimension("dpsi"), Dimension::FREQUENCY);
        assert_eq!(state_dimension("du"), Dimension::SPEED);
        assert_eq!(state_dimension("phi"), Dimension::NONE);
    }
}
