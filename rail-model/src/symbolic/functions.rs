//! The functions of the expression language, in one table.
//!
//! Each entry of the [`define_functions!`] invocation below is one
//! function: the variant of [`Func`] that names it in expressions and its
//! [`FuncSpec`], which holds everything the rest of the crate needs about
//! it: its name and arity in the language, how it evaluates on numbers
//! ([`Eval`]), its derivative, the Rust the code generator writes for it
//! ([`Code`]) and its dimension rule ([`DimRule`]). The evaluator, the
//! simplifier, the parser, the code generator and the dimension inference
//! all read the spec, so adding a function is one entry here.
//!
//! The engine holds no physics: the elementary functions are defined here,
//! Kalker's creep coefficients are registered from [`crate::contact`]
//! ([`crate::contact::KALKER_F11`], ...) and `conicity` from
//! [`crate::profile::model_function`], where their formulas live.
//!
//! The order of the entries is the order of [`Func`] (`Ord`), which the
//! canonical form sorts calls by, and the order in which "unknown
//! function" messages list the names: append new entries at the end.

use super::Expr;
use crate::units::Dimension;

/// How a function evaluates on numbers.
#[derive(Clone, Copy, Debug)]
pub enum Eval {
    /// A one-argument function on `f64`. A NaN result from arguments
    /// without NaN is reported as outside the function's domain.
    Unary(fn(f64) -> f64),
    /// A function of all its arguments (exactly `arity` of them), returning
    /// its own domain error message.
    Fallible(fn(&[f64]) -> Result<f64, String>),
    /// Evaluated when the model is loaded, from arguments that may be
    /// quoted texts (the loader calls it; see `symbolic::parse_with`); the
    /// expression holds the resulting number, so it is never applied to
    /// numbers.
    LoadTime,
}

/// The Rust the code generator writes for a call, with the arguments'
/// code `a, b, ...`.
#[derive(Clone, Copy, Debug)]
pub enum Code {
    /// `f64::NAME(a)`: the method of `f64` of this name.
    F64Method(&'static str),
    /// `::rail_core::PATH(a, b, ...).unwrap_or(f64::NAN)`: a function of the
    /// arguments returning `Result<f64, _>` at this path under `rail_core`
    /// (which re-exports this crate's modules). A domain error becomes NaN,
    /// which the generated model's checks report.
    Fallible(&'static str),
    /// None: a load-time function is folded to a number before generation.
    Folded,
}

/// The dimension of a call from the dimensions of its arguments
/// (`crate::model::dims` applies it; see docs/model-format.md, "Units").
#[derive(Clone, Copy, Debug)]
pub enum DimRule {
    /// Takes a pure number (an angle in rad for the trigonometric
    /// functions) and gives a pure number; a dimensioned argument is an
    /// error.
    PureNumber,
    /// The argument's dimension.
    Same,
    /// The argument's dimension raised to this power (`sqrt`: 1/2).
    Power(f64),
    /// Each argument needs a dimension (with what it is, for messages); the
    /// result has `result`.
    Args {
        /// The dimension of each argument, in order, and its meaning.
        args: &'static [(Dimension, &'static str)],
        /// The dimension of the result.
        result: Dimension,
    },
    /// A pure number whatever the arguments (a load-time function, folded
    /// before the inference sees it).
    Number,
}

/// Everything the engine needs to know about one function.
#[derive(Clone, Copy, Debug)]
pub struct FuncSpec {
    /// The name in the expression language, e.g. `kalker_f22`.
    pub name: &'static str,
    /// The number of arguments.
    pub arity: usize,
    /// How it evaluates on numbers.
    pub eval: Eval,
    /// `d f(x) / dx` at `x` of a one-argument function, as an expression;
    /// `None` if the function has no symbolic derivative.
    pub derivative: Option<fn(&Expr) -> Expr>,
    /// The Rust the code generator writes for a call.
    pub code: Code,
    /// The dimension rule.
    pub dims: DimRule,
}

impl FuncSpec {
    /// An elementary function of one pure-number argument, evaluated and
    /// generated as the `f64` method of the same name.
    pub const fn unary(name: &'static str, f: fn(f64) -> f64, derivative: fn(&Expr) -> Expr) -> FuncSpec {
        FuncSpec {
            name,
            arity: 1,
            eval: Eval::Unary(f),
            derivative: Some(derivative),
            code: Code::F64Method(name),
            dims: DimRule::PureNumber,
        }
    }

    /// The same function with another dimension rule.
    pub const fn with_dims(self, dims: DimRule) -> FuncSpec {
        FuncSpec { dims, ..self }
    }
}

/// Declares [`Func`] and its table from `Variant => spec` entries: the enum
/// (in entry order), [`Func::ALL`] and [`Func::spec`].
macro_rules! define_functions {
    ($($(#[$doc:meta])* $variant:ident => $spec:expr,)*) => {
        /// Built-in functions of the expression language; each one's
        /// [`FuncSpec`] is in the table of [`crate::symbolic::functions`].
        ///
        /// The contact functions evaluate Hertz contact and Kalker's linear
        /// creep coefficients (see [`crate::contact`]); their arguments are, in
        /// order, the normal load per wheel N [N], the wheel rolling radius r_w
        /// [m], the wheel transverse profile radius R_w [m] (`inf` for a coned
        /// tread), the rail head radius R_r [m], Young's modulus E [Pa] and
        /// Poisson's ratio nu [-].
        ///
        /// `conicity(wheel, rail, gauge, inclination, amplitude)` is a
        /// *load-time* function: its profile arguments are quoted texts
        /// (built-in names or file paths relative to the model file), the
        /// others constant numbers (gauge [m], rail inclination as a ratio
        /// such as `1/40`, amplitude [m]). The model loader evaluates it from
        /// the profiles ([`crate::profile::model_function`]) and puts the
        /// number in the expression, recording where it came from in the
        /// parameter's source; no `Conicity` call survives loading, and
        /// [`Func::apply`] and the code generator refuse one.
        #[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
        pub enum Func {
            $($(#[$doc])* $variant,)*
        }

        /// The specs in entry order, for compile-time reads.
        const SPECS: [FuncSpec; [$(stringify!($variant)),*].len()] = [$($spec),*];
        /// The specs, indexed by `Func as usize`.
        static TABLE: [FuncSpec; SPECS.len()] = SPECS;

        impl Func {
            /// Every function, in table order.
            pub const ALL: [Func; [$(stringify!($variant)),*].len()] = [$(Func::$variant),*];

            /// Everything known about the function: name, arity, evaluation,
            /// derivative, generated code, dimension rule.
            pub fn spec(self) -> &'static FuncSpec {
                &TABLE[self as usize]
            }
        }
    };
}

define_functions! {
    /// `sqrt(x)`.
    Sqrt => FuncSpec::unary("sqrt", f64::sqrt, |x| {
        Expr::mul(vec![Expr::Num(0.5), Expr::pow(Expr::call(Func::Sqrt, vec![x.clone()]), Expr::Num(-1.0))])
    })
    .with_dims(DimRule::Power(0.5)),
    /// `exp(x)`.
    Exp => FuncSpec::unary("exp", f64::exp, |x| Expr::call(Func::Exp, vec![x.clone()])),
    /// Natural logarithm `ln(x)`.
    Ln => FuncSpec::unary("ln", f64::ln, |x| Expr::pow(x.clone(), Expr::Num(-1.0))),
    /// Base-10 logarithm `log10(x)`.
    Log10 => FuncSpec::unary("log10", f64::log10, |x| {
        Expr::mul(vec![Expr::Num(1.0 / std::f64::consts::LN_10), Expr::pow(x.clone(), Expr::Num(-1.0))])
    }),
    /// `sin(x)`, x in rad.
    Sin => FuncSpec::unary("sin", f64::sin, |x| Expr::call(Func::Cos, vec![x.clone()])),
    /// `cos(x)`, x in rad.
    Cos => FuncSpec::unary("cos", f64::cos, |x| Expr::neg(Expr::call(Func::Sin, vec![x.clone()]))),
    /// `tan(x)`, x in rad.
    Tan => FuncSpec::unary("tan", f64::tan, |x| Expr::pow(Expr::call(Func::Cos, vec![x.clone()]), Expr::Num(-2.0))),
    /// `asin(x)` [rad].
    Asin => FuncSpec::unary("asin", f64::asin, |x| {
        Expr::pow(Expr::add(vec![Expr::Num(1.0), Expr::neg(Expr::pow(x.clone(), Expr::Num(2.0)))]), Expr::Num(-0.5))
    }),
    /// `acos(x)` [rad].
    Acos => FuncSpec::unary("acos", f64::acos, |x| {
        Expr::neg(Expr::pow(
            Expr::add(vec![Expr::Num(1.0), Expr::neg(Expr::pow(x.clone(), Expr::Num(2.0)))]),
            Expr::Num(-0.5),
        ))
    }),
    /// `atan(x)` [rad].
    Atan => FuncSpec::unary("atan", f64::atan, |x| {
        Expr::pow(Expr::add(vec![Expr::Num(1.0), Expr::pow(x.clone(), Expr::Num(2.0))]), Expr::Num(-1.0))
    }),
    /// `sinh(x)`.
    Sinh => FuncSpec::unary("sinh", f64::sinh, |x| Expr::call(Func::Cosh, vec![x.clone()])),
    /// `cosh(x)`.
    Cosh => FuncSpec::unary("cosh", f64::cosh, |x| Expr::call(Func::Sinh, vec![x.clone()])),
    /// `tanh(x)`.
    Tanh => FuncSpec::unary("tanh", f64::tanh, |x| Expr::pow(Expr::call(Func::Cosh, vec![x.clone()]), Expr::Num(-2.0))),
    /// `abs(x)`.
    // d|x|/dx = x/|x|, undefined at 0 (evaluates to NaN there).
    Abs => FuncSpec::unary("abs", f64::abs, |x| {
        Expr::mul(vec![x.clone(), Expr::pow(Expr::call(Func::Abs, vec![x.clone()]), Expr::Num(-1.0))])
    })
    .with_dims(DimRule::Same),
    /// `kalker_f11(N, r_w, R_w, R_r, E, nu)`: Kalker's longitudinal creep coefficient f11 [N].
    KalkerF11 => crate::contact::KALKER_F11,
    /// `kalker_f22(N, r_w, R_w, R_r, E, nu)`: Kalker's lateral creep coefficient f22 [N].
    KalkerF22 => crate::contact::KALKER_F22,
    /// `kalker_f23(N, r_w, R_w, R_r, E, nu)`: Kalker's lateral/spin creep coefficient f23 [N m].
    KalkerF23 => crate::contact::KALKER_F23,
    /// `conicity(wheel, rail, gauge, inclination, amplitude)`, evaluated at load.
    Conicity => crate::profile::model_function::CONICITY,
    /// `hertz_stiffness(N, r_w, R_w, R_r, E, nu)`: linearised Hertz normal contact stiffness [N/m].
    HertzStiffness => crate::contact::HERTZ_STIFFNESS,
}

/// The largest arity in the table (the evaluator's argument buffer).
pub const MAX_ARITY: usize = {
    let mut m = 0;
    let mut i = 0;
    while i < SPECS.len() {
        if SPECS[i].arity > m {
            m = SPECS[i].arity;
        }
        i += 1;
    }
    m
};

impl Func {
    /// Functions evaluated when the model is loaded (their arguments may be
    /// quoted texts); see the type's documentation.
    pub fn is_load_time(self) -> bool {
        matches!(self.spec().eval, Eval::LoadTime)
    }

    /// The name in the expression language, e.g. `kalker_f22`.
    pub fn name(self) -> &'static str {
        self.spec().name
    }

    /// The number of arguments (1, or 6 for the contact functions).
    pub fn arity(self) -> usize {
        self.spec().arity
    }

    /// The function with this name in the expression language, if any.
    pub fn from_name(name: &str) -> Option<Func> {
        Self::ALL.into_iter().find(|f| f.name() == name)
    }

    /// Evaluates the function; `Err` carries a message for a domain error.
    pub fn apply(self, a: &[f64]) -> Result<f64, String> {
        let spec = self.spec();
        match spec.eval {
            Eval::Unary(f) => {
                let x = a.first().copied().unwrap_or(f64::NAN);
                let r = f(x);
                if r.is_nan() && !a.iter().any(|v| v.is_nan()) {
                    return Err(format!("{}({}) is outside the function's domain", spec.name, super::fmt_num(x)));
                }
                Ok(r)
            }
            Eval::Fallible(f) => {
                if a.len() != spec.arity {
                    return Err(format!("{} takes {} arguments", spec.name, spec.arity));
                }
                f(a)
            }
            Eval::LoadTime => Err(format!(
                "{}(...) is evaluated when the model is loaded; it cannot be applied to numbers",
                spec.name
            )),
        }
    }

    /// Derivative of a one-argument function at `x`, as an expression.
    /// `None` for the multi-argument contact functions, which are
    /// differentiated numerically by [`Expr::diff`]'s caller if needed.
    pub(crate) fn derivative(self, x: &Expr) -> Option<Expr> {
        self.spec().derivative.map(|d| d(x))
    }
}
