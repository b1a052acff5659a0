//! Symbolic expressions: parsing with source spans, canonical simplification,
//! exact derivatives, linear-coefficient extraction and evaluation.
//!
//! Every matrix entry of a model is an [`Expr`] in the model's parameters and
//! the running speed `v` (m/s). This is the one representation both the
//! runtime path ([`Expr::eval`], [`Compiled`]) and the compile-time generator
//! consume, so the physics is written once.
//!
//! Canonical form (what [`Expr::simplify`] returns):
//! - subtraction `a - b` is `a + (-1)*b`, division `a / b` is `a * b^-1`;
//! - `Add` and `Mul` are flat, hold at least two operands, sorted by a total
//!   order, with at most one numeric operand (first);
//! - like terms and like factors are collected (`2*x + 3*x = 5*x`,
//!   `x*x^2 = x^3`);
//! - calls and powers whose operands are all numbers are folded.

use std::cmp::Ordering;
use std::collections::{BTreeMap, BTreeSet};
use std::fmt;
use std::ops::Range;

pub mod functions;
pub use functions::{Func, FuncSpec, MAX_ARITY};

/// A symbolic expression in canonical or raw form.
#[derive(Clone, Debug, PartialEq)]
pub enum Expr {
    /// A number.
    Num(f64),
    /// A symbol: a parameter, `v` [m/s], or a state or input inside a contact force.
    Sym(String),
    /// Sum of the operands.
    Add(Vec<Expr>),
    /// Product of the operands.
    Mul(Vec<Expr>),
    /// Power `base ^ exponent`.
    Pow(Box<Expr>, Box<Expr>),
    /// A built-in function applied to its arguments.
    Call(Func, Vec<Expr>),
}

impl Default for Expr {
    /// The number 0, the placeholder left behind when a subtree is moved out.
    fn default() -> Expr {
        Expr::Num(0.0)
    }
}

impl Drop for Expr {
    /// Frees the tree iteratively: the derived drop recurses once per level
    /// and overflows the stack on a tree a few ten thousand levels deep.
    fn drop(&mut self) {
        fn detach(e: &mut Expr, out: &mut Vec<Expr>) {
            match e {
                Expr::Add(v) | Expr::Mul(v) | Expr::Call(_, v) => {
                    out.extend(v.drain(..).filter(|c| !matches!(c, Expr::Num(_) | Expr::Sym(_))))
                }
                Expr::Pow(b, x) => {
                    for c in [&mut **b, &mut **x] {
                        if !matches!(c, Expr::Num(_) | Expr::Sym(_)) {
                            out.push(std::mem::take(c));
                        }
                    }
                }
                Expr::Num(_) | Expr::Sym(_) => {}
            }
        }
        let mut stack = Vec::new();
        detach(self, &mut stack);
        while let Some(mut e) = stack.pop() {
            detach(&mut e, &mut stack);
        }
    }
}

/// Whether `base^e` for one of `exps` is an undefined constant (`0^-1`,
/// `sqrt(-1)^2`): then the powers must not be combined.
fn undefined_factor(base: &Expr, exps: &[Expr]) -> bool {
    is_undefined_constant(base)
        || match base {
            Expr::Num(b) => exps.iter().any(|e| matches!(e, Expr::Num(x) if !powf(*b, *x).is_finite())),
            _ => false,
        }
}

/// Whether a canonical operand is a constant that is not a finite number
/// (`inf`, or a part left unfolded because it evaluates to NaN or inf):
/// multiplying it by 0 or cancelling it must not make it disappear.
fn is_undefined_constant(e: &Expr) -> bool {
    match e {
        Expr::Num(x) => !x.is_finite(),
        Expr::Sym(_) => false,
        _ => !e.has_symbols(),
    }
}

/// The deepest tree the recursive walks ([`Expr::simplify`],
/// [`Expr::diff`], `Display`) descend into: 2048 levels, four times what
/// [`parse`] can produce. Deeper subtrees (only trees built through the
/// API) are left as they are, refused, or printed as `...`, so that the
/// walks stay within a bounded stack.
pub const MAX_DEPTH: usize = 2048;

thread_local! {
    static WALK_DEPTH: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
}

/// Counts one level of a recursive walk for as long as it lives.
struct DepthGuard;

impl DepthGuard {
    /// `None` when the walk is already `MAX_DEPTH` levels deep.
    fn enter() -> Option<DepthGuard> {
        WALK_DEPTH.with(|d| {
            if d.get() >= MAX_DEPTH {
                None
            } else {
                d.set(d.get() + 1);
                Some(DepthGuard)
            }
        })
    }
}

impl Drop for DepthGuard {
    fn drop(&mut self) {
        WALK_DEPTH.with(|d| d.set(d.get().saturating_sub(1)));
    }
}

fn rank(e: &Expr) -> u8 {
    match e {
        Expr::Num(_) => 0,
        Expr::Sym(_) => 1,
        Expr::Call(..) => 2,
        Expr::Pow(..) => 3,
        Expr::Mul(_) => 4,
        Expr::Add(_) => 5,
    }
}

fn cmp_slices(a: &[Expr], b: &[Expr]) -> Ordering {
    for (x, y) in a.iter().zip(b) {
        let o = x.total_cmp(y);
        if o != Ordering::Equal {
            return o;
        }
    }
    a.len().cmp(&b.len())
}

impl Expr {
    /// The symbol `name`.
    pub fn sym(name: &str) -> Expr {
        Expr::Sym(name.to_string())
    }
    /// The simplified sum of `v`.
    pub fn add(v: Vec<Expr>) -> Expr {
        Expr::Add(v).into_simplified()
    }
    /// The simplified product of `v`.
    pub fn mul(v: Vec<Expr>) -> Expr {
        Expr::Mul(v).into_simplified()
    }
    /// The simplified power `b ^ e`.
    pub fn pow(b: Expr, e: Expr) -> Expr {
        Expr::Pow(Box::new(b), Box::new(e)).into_simplified()
    }
    /// `-e` as `(-1) * e`, simplified.
    #[allow(clippy::should_implement_trait)] // a simplifying constructor, not an operator
    pub fn neg(e: Expr) -> Expr {
        Expr::mul(vec![Expr::Num(-1.0), e])
    }
    /// The call `f(args)`, folded to a number when every argument is one.
    pub fn call(f: Func, args: Vec<Expr>) -> Expr {
        Expr::Call(f, args).into_simplified()
    }
    /// `a - b` as `a + (-1) * b`, simplified.
    #[allow(clippy::should_implement_trait)] // a simplifying constructor, not an operator
    pub fn sub(a: Expr, b: Expr) -> Expr {
        Expr::add(vec![a, Expr::neg(b)])
    }
    /// `a / b` as `a * b^-1`, simplified.
    #[allow(clippy::should_implement_trait)] // a simplifying constructor, not an operator
    pub fn div(a: Expr, b: Expr) -> Expr {
        Expr::mul(vec![a, Expr::pow(b, Expr::Num(-1.0))])
    }

    /// Whether this is the number 0.
    pub fn is_zero(&self) -> bool {
        matches!(self, Expr::Num(x) if *x == 0.0)
    }

    /// The value if this is a number.
    pub fn as_num(&self) -> Option<f64> {
        match self {
            Expr::Num(x) => Some(*x),
            _ => None,
        }
    }

    /// A total order used to sort operands into canonical form.
    pub fn total_cmp(&self, other: &Expr) -> Ordering {
        match rank(self).cmp(&rank(other)) {
            Ordering::Equal => {}
            o => return o,
        }
        match (self, other) {
            (Expr::Num(a), Expr::Num(b)) => a.total_cmp(b),
            (Expr::Sym(a), Expr::Sym(b)) => a.cmp(b),
            (Expr::Call(f, a), Expr::Call(g, b)) => f.cmp(g).then_with(|| cmp_slices(a, b)),
            (Expr::Pow(a, x), Expr::Pow(b, y)) => a.total_cmp(b).then_with(|| x.total_cmp(y)),
            (Expr::Mul(a), Expr::Mul(b)) | (Expr::Add(a), Expr::Add(b)) => cmp_slices(a, b),
            _ => Ordering::Equal,
        }
    }

    /// Returns the canonical form (see the module documentation); a
    /// subtree below [`MAX_DEPTH`] levels is returned as it is.
    ///
    /// A subtree already in canonical form ([`Expr::is_canonical`]) is
    /// copied rather than rebuilt, so simplifying a combination of
    /// simplified parts costs a walk of the parts, not their
    /// reconstruction; the result is the same tree either way.
    pub fn simplify(&self) -> Expr {
        let Some(_level) = DepthGuard::enter() else { return self.clone() };
        if self.is_canonical() {
            return self.clone();
        }
        match self {
            Expr::Num(_) | Expr::Sym(_) => self.clone(),
            Expr::Add(terms) => simplify_add(terms.iter().map(|t| t.simplify()).collect()),
            Expr::Mul(factors) => simplify_mul(factors.iter().map(|f| f.simplify()).collect()),
            Expr::Pow(b, e) => simplify_pow(b.simplify(), e.simplify()),
            Expr::Call(f, args) => simplify_call(*f, args.iter().map(|a| a.simplify()).collect()),
        }
    }

    /// [`Expr::simplify`] of an expression given by value: its canonical
    /// subtrees are moved into the result, not copied.
    pub fn into_simplified(mut self) -> Expr {
        let Some(_level) = DepthGuard::enter() else { return self };
        if self.is_canonical() {
            return self;
        }
        let owned =
            |v: &mut Vec<Expr>| -> Vec<Expr> { std::mem::take(v).into_iter().map(Expr::into_simplified).collect() };
        match &mut self {
            Expr::Num(_) | Expr::Sym(_) => self,
            Expr::Add(terms) => simplify_add(owned(terms)),
            Expr::Mul(factors) => simplify_mul(owned(factors)),
            Expr::Pow(b, e) => {
                simplify_pow(std::mem::take(&mut **b).into_simplified(), std::mem::take(&mut **e).into_simplified())
            }
            Expr::Call(f, args) => simplify_call(*f, owned(args)),
        }
    }

    /// Whether [`Expr::simplify`] returns this expression unchanged, decided
    /// without building anything. Conservative: `false` where the rules
    /// would need to run to tell (a zero coefficient, a non-finite number,
    /// a repeated base or term, a subtree deeper than [`MAX_DEPTH`]), so
    /// `true` always means canonical.
    pub fn is_canonical(&self) -> bool {
        self.canonical_within(WALK_DEPTH.with(|d| MAX_DEPTH.saturating_sub(d.get())))
    }

    /// [`Expr::is_canonical`] with `levels` levels left before
    /// [`MAX_DEPTH`] (what `DepthGuard` would allow), counted here rather
    /// than in the thread-local counter at every node.
    fn canonical_within(&self, levels: usize) -> bool {
        let Some(below) = levels.checked_sub(1) else { return false };
        let all = |v: &[Expr]| v.iter().all(|c| c.canonical_within(below));
        match self {
            Expr::Num(_) | Expr::Sym(_) => true,
            Expr::Add(terms) => canonical_sum(terms) && all(terms),
            Expr::Mul(factors) => canonical_product(factors) && all(factors),
            Expr::Pow(b, e) => canonical_power(b, e) && b.canonical_within(below) && e.canonical_within(below),
            Expr::Call(f, args) => {
                let folds = args.iter().all(|a| matches!(a, Expr::Num(_))) && {
                    let vals: Vec<f64> = args.iter().filter_map(Expr::as_num).collect();
                    f.apply(&vals).is_ok_and(f64::is_finite)
                };
                !folds && all(args)
            }
        }
    }

    /// All symbol names that occur in the expression.
    pub fn symbols(&self) -> BTreeSet<String> {
        let mut s = BTreeSet::new();
        self.collect_symbols(&mut s);
        s
    }

    fn collect_symbols(&self, out: &mut BTreeSet<String>) {
        let mut stack = vec![self];
        while let Some(e) = stack.pop() {
            match e {
                Expr::Num(_) => {}
                Expr::Sym(n) => {
                    out.insert(n.clone());
                }
                Expr::Add(v) | Expr::Mul(v) | Expr::Call(_, v) => stack.extend(v.iter()),
                Expr::Pow(b, x) => {
                    stack.push(b);
                    stack.push(x);
                }
            }
        }
    }

    /// Whether the symbol `name` occurs in the expression (iterative).
    pub fn depends_on(&self, name: &str) -> bool {
        self.depends_on_any(&[name])
    }

    /// Whether any of the symbols `names` occurs in the expression
    /// (iterative; one walk for all of them).
    pub fn depends_on_any(&self, names: &[&str]) -> bool {
        let mut stack = vec![self];
        while let Some(e) = stack.pop() {
            match e {
                Expr::Num(_) => {}
                Expr::Sym(n) if names.contains(&n.as_str()) => return true,
                Expr::Sym(_) => {}
                Expr::Add(v) | Expr::Mul(v) | Expr::Call(_, v) => stack.extend(v.iter()),
                Expr::Pow(b, x) => {
                    stack.push(b);
                    stack.push(x);
                }
            }
        }
        false
    }

    /// Replaces symbols by expressions and simplifies.
    pub fn substitute(&self, map: &BTreeMap<String, Expr>) -> Expr {
        self.map_symbols(&|n| map.get(n).cloned()).simplify()
    }

    fn map_symbols(&self, f: &dyn Fn(&str) -> Option<Expr>) -> Expr {
        match self {
            Expr::Num(_) => self.clone(),
            Expr::Sym(n) => f(n).unwrap_or_else(|| self.clone()),
            Expr::Add(v) => Expr::Add(v.iter().map(|e| e.map_symbols(f)).collect()),
            Expr::Mul(v) => Expr::Mul(v.iter().map(|e| e.map_symbols(f)).collect()),
            Expr::Call(g, v) => Expr::Call(*g, v.iter().map(|e| e.map_symbols(f)).collect()),
            Expr::Pow(b, e) => Expr::Pow(Box::new(b.map_symbols(f)), Box::new(e.map_symbols(f))),
        }
    }

    /// Exact derivative with respect to the symbol `x`, simplified.
    ///
    /// Fails only for a contact function (`kalker_*`) whose arguments depend
    /// on `x`: those have no closed-form derivative here.
    pub fn diff(&self, x: &str) -> Result<Expr, String> {
        let Some(_level) = DepthGuard::enter() else {
            return Err(format!("the expression is nested more than {MAX_DEPTH} levels deep to differentiate"));
        };
        if !self.depends_on(x) {
            return Ok(Expr::Num(0.0));
        }
        Ok(match self {
            Expr::Num(_) => Expr::Num(0.0),
            Expr::Sym(n) => Expr::Num(if n == x { 1.0 } else { 0.0 }),
            Expr::Add(v) => Expr::add(v.iter().map(|t| t.diff(x)).collect::<Result<_, _>>()?),
            Expr::Mul(v) => {
                let mut terms = Vec::with_capacity(v.len());
                for i in 0..v.len() {
                    let d = v[i].diff(x)?;
                    if d.is_zero() {
                        continue;
                    }
                    let mut f: Vec<Expr> = v.clone();
                    f[i] = d;
                    terms.push(Expr::Mul(f));
                }
                Expr::add(terms)
            }
            Expr::Pow(b, e) => {
                if !e.depends_on(x) {
                    // d(b^e) = e * b^(e-1) * db
                    Expr::mul(vec![
                        (**e).clone(),
                        Expr::pow((**b).clone(), Expr::add(vec![(**e).clone(), Expr::Num(-1.0)])),
                        b.diff(x)?,
                    ])
                } else {
                    // d(b^e) = b^e * (de*ln b + e*db/b)
                    Expr::mul(vec![
                        self.clone(),
                        Expr::add(vec![
                            Expr::mul(vec![e.diff(x)?, Expr::call(Func::Ln, vec![(**b).clone()])]),
                            Expr::mul(vec![(**e).clone(), b.diff(x)?, Expr::pow((**b).clone(), Expr::Num(-1.0))]),
                        ]),
                    ])
                }
            }
            Expr::Call(f, args) => {
                if args.len() != 1 {
                    return Err(format!(
                        "{} has no symbolic derivative; its arguments must not depend on '{}'",
                        f.name(),
                        x
                    ));
                }
                let d = f.derivative(&args[0]).ok_or_else(|| format!("{} has no derivative", f.name()))?;
                Expr::mul(vec![d, args[0].diff(x)?])
            }
        })
    }

    /// Evaluates with `lookup` giving the value of each symbol, in IEEE
    /// arithmetic, operands left to right. Iterative (an explicit stack), so
    /// any depth of tree is safe; `Err` for an unknown symbol or a domain
    /// error of a function.
    pub fn eval(&self, lookup: &dyn Fn(&str) -> Option<f64>) -> Result<f64, String> {
        enum Step<'e> {
            Visit(&'e Expr),
            Combine(&'e Expr),
        }
        let mut work = vec![Step::Visit(self)];
        let mut vals: Vec<f64> = Vec::new();
        while let Some(step) = work.pop() {
            match step {
                Step::Visit(e) => match e {
                    Expr::Num(x) => vals.push(*x),
                    Expr::Sym(n) => vals.push(lookup(n).ok_or_else(|| format!("no value for '{n}'"))?),
                    Expr::Add(v) | Expr::Mul(v) | Expr::Call(_, v) => {
                        work.push(Step::Combine(e));
                        work.extend(v.iter().rev().map(Step::Visit));
                    }
                    Expr::Pow(b, x) => {
                        work.push(Step::Combine(e));
                        work.push(Step::Visit(x));
                        work.push(Step::Visit(b));
                    }
                },
                Step::Combine(e) => {
                    let n = match e {
                        Expr::Add(v) | Expr::Mul(v) | Expr::Call(_, v) => v.len(),
                        _ => 2,
                    };
                    let k = vals.len().saturating_sub(n);
                    let r = match e {
                        Expr::Add(_) => vals[k..].iter().fold(0.0, |a, b| a + b),
                        Expr::Mul(_) => vals[k..].iter().fold(1.0, |a, b| a * b),
                        Expr::Call(f, _) => f.apply(&vals[k..])?,
                        _ => powf(vals[k], vals.get(k + 1).copied().unwrap_or(f64::NAN)),
                    };
                    vals.truncate(k);
                    vals.push(r);
                }
            }
        }
        Ok(vals.pop().unwrap_or(f64::NAN))
    }

    /// The depth of the tree (a leaf has depth 1), computed iteratively.
    /// Trees from [`parse`] are at most about `2 * MAX_NESTING` deep, and
    /// simplification, substitution and differentiation keep them within a
    /// small multiple of that, which bounds the recursion of the walks that
    /// recurse ([`Expr::simplify`], [`Expr::diff`], `Display`).
    pub fn depth(&self) -> usize {
        let mut max = 0;
        let mut stack = vec![(self, 1usize)];
        while let Some((e, d)) = stack.pop() {
            max = max.max(d);
            match e {
                Expr::Num(_) | Expr::Sym(_) => {}
                Expr::Add(v) | Expr::Mul(v) | Expr::Call(_, v) => stack.extend(v.iter().map(|c| (c, d + 1))),
                Expr::Pow(b, x) => {
                    stack.push((b, d + 1));
                    stack.push((x, d + 1));
                }
            }
        }
        max
    }

    /// Whether any symbol occurs in the expression (iterative).
    pub fn has_symbols(&self) -> bool {
        let mut stack = vec![self];
        while let Some(e) = stack.pop() {
            match e {
                Expr::Num(_) => {}
                Expr::Sym(_) => return true,
                Expr::Add(v) | Expr::Mul(v) | Expr::Call(_, v) => stack.extend(v.iter()),
                Expr::Pow(b, x) => {
                    stack.push(b);
                    stack.push(x);
                }
            }
        }
        false
    }

    /// Number of nodes, a rough measure of evaluation cost.
    pub fn size(&self) -> usize {
        match self {
            Expr::Num(_) | Expr::Sym(_) => 1,
            Expr::Add(v) | Expr::Mul(v) | Expr::Call(_, v) => 1 + v.iter().map(|e| e.size()).sum::<usize>(),
            Expr::Pow(b, e) => 1 + b.size() + e.size(),
        }
    }
}

/// `b^e` with exact integer powers, so that `x^2` of a negative `x` is fine.
pub fn powf(b: f64, e: f64) -> f64 {
    if e == e.trunc() && e.abs() <= 64.0 {
        b.powi(e as i32)
    } else {
        b.powf(e)
    }
}

/// A call with simplified arguments, folded to a number when every
/// argument is one and the value is finite.
fn simplify_call(f: Func, args: Vec<Expr>) -> Expr {
    if let Some(vals) = args.iter().map(|a| a.as_num()).collect::<Option<Vec<f64>>>() {
        if let Ok(r) = f.apply(&vals) {
            if r.is_finite() {
                return Expr::Num(r);
            }
        }
    }
    Expr::Call(f, args)
}

/// The top level of [`Expr::is_canonical`] for a sum (the operands are
/// checked by the caller): what `simplify_add` of these operands, each
/// canonical, would return unchanged.
fn canonical_sum(terms: &[Expr]) -> bool {
    if terms.len() < 2 {
        return false;
    }
    for (i, t) in terms.iter().enumerate() {
        match t {
            Expr::Add(_) => return false,
            // One constant, first; `0 + c` is c exactly for a finite c.
            Expr::Num(c) if i > 0 || *c == 0.0 || !c.is_finite() => return false,
            // A zero coefficient would drop or keep the term by other rules.
            Expr::Mul(f) if matches!(f.first(), Some(Expr::Num(c)) if *c == 0.0) => return false,
            _ => {}
        }
    }
    if !terms.windows(2).all(|w| w[0].total_cmp(&w[1]) == Ordering::Less) {
        return false;
    }
    // Like terms (the same rest with other coefficients) would be collected.
    let start = usize::from(matches!(terms[0], Expr::Num(_)));
    let rest = &terms[start..];
    !rest
        .iter()
        .enumerate()
        .any(|(i, a)| rest[i + 1..].iter().any(|b| Rest::of(a).1.cmp(Rest::of(b).1) == Ordering::Equal))
}

/// The top level of [`Expr::is_canonical`] for a product (the factors are
/// checked by the caller): what `simplify_mul` of these factors, each
/// canonical, would return unchanged.
fn canonical_product(factors: &[Expr]) -> bool {
    if factors.len() < 2 {
        return false;
    }
    for (i, f) in factors.iter().enumerate() {
        match f {
            Expr::Mul(_) => return false,
            // One coefficient, first, neither 1 nor 0; `1 * c` is c exactly for a finite c.
            Expr::Num(c) if i > 0 || *c == 0.0 || *c == 1.0 || !c.is_finite() => return false,
            _ => {}
        }
    }
    let start = usize::from(matches!(factors[0], Expr::Num(_)));
    let rest = &factors[start..];
    // A number times a single sum is distributed.
    if start == 1 && rest.len() == 1 && matches!(rest[0], Expr::Add(_)) {
        return false;
    }
    if !rest.windows(2).all(|w| w[0].total_cmp(&w[1]) == Ordering::Less) {
        return false;
    }
    // Powers of one base would be combined.
    !rest
        .iter()
        .enumerate()
        .any(|(i, a)| rest[i + 1..].iter().any(|b| pow_base(a).total_cmp(pow_base(b)) == Ordering::Equal))
}

/// The top level of [`Expr::is_canonical`] for `b ^ e` (both checked by
/// the caller): what `simplify_pow` would return unchanged.
fn canonical_power(b: &Expr, e: &Expr) -> bool {
    match (b, e) {
        (_, Expr::Num(ev)) if *ev == 0.0 || *ev == 1.0 => false,
        (Expr::Num(bv), Expr::Num(ev)) => !powf(*bv, *ev).is_finite(),
        (Expr::Pow(..) | Expr::Mul(_), Expr::Num(ev)) => *ev != ev.trunc(),
        (_, Expr::Num(_)) => true,
        (Expr::Num(bv), _) => *bv != 1.0,
        _ => true,
    }
}

/// Splits a canonical term into its numeric coefficient and the rest.
fn split_coeff(mut t: Expr) -> (f64, Expr) {
    match &mut t {
        Expr::Num(x) => (*x, Expr::Num(1.0)),
        Expr::Mul(f) => {
            if let Some(Expr::Num(c)) = f.first() {
                let c = *c;
                f.remove(0);
                let rest = if f.len() == 1 { f.pop().unwrap_or(Expr::Num(1.0)) } else { Expr::Mul(std::mem::take(f)) };
                (c, rest)
            } else {
                (1.0, t)
            }
        }
        _ => (1.0, t),
    }
}

/// The operands of a sum (itself for any other expression), moved out.
fn into_operands(mut e: Expr, flat: &mut Vec<Expr>, of_add: bool) {
    match &mut e {
        Expr::Add(inner) if of_add => flat.append(inner),
        Expr::Mul(inner) if !of_add => flat.append(inner),
        _ => flat.push(e),
    }
}

/// The part of a term that like terms share, as `split_coeff` would leave
/// it, borrowed from the term: one expression, or the factors of a product.
#[derive(Clone, Copy)]
enum Rest<'e> {
    One(&'e Expr),
    Many(&'e [Expr]),
}

impl<'e> Rest<'e> {
    /// The coefficient and the rest of `t`, as `split_coeff(t)` gives them.
    fn of(t: &'e Expr) -> (f64, Rest<'e>) {
        const ONE: &Expr = &Expr::Num(1.0);
        match t {
            Expr::Num(x) => (*x, Rest::One(ONE)),
            Expr::Mul(f) => match f.first() {
                Some(Expr::Num(c)) if f.len() == 2 => (*c, Rest::One(&f[1])),
                Some(Expr::Num(c)) => (*c, Rest::Many(&f[1..])),
                _ => (1.0, Rest::One(t)),
            },
            _ => (1.0, Rest::One(t)),
        }
    }

    /// `Expr::total_cmp` of the expressions the two rests stand for.
    fn cmp(self, other: Rest) -> Ordering {
        match (self, other) {
            (Rest::One(a), Rest::One(b)) => a.total_cmp(b),
            (Rest::Many(a), Rest::Many(b)) => cmp_slices(a, b),
            (Rest::One(a), Rest::Many(b)) => match a {
                Expr::Mul(v) => cmp_slices(v, b),
                _ => rank(a).cmp(&4),
            },
            (Rest::Many(_), Rest::One(_)) => other.cmp(self).reverse(),
        }
    }

    /// Whether the rest is the number 1 (the term is a constant).
    fn is_one(self) -> bool {
        matches!(self, Rest::One(Expr::Num(x)) if *x == 1.0)
    }
}

fn simplify_add(terms: Vec<Expr>) -> Expr {
    let mut flat = Vec::with_capacity(terms.len());
    for t in terms {
        into_operands(t, &mut flat, true);
    }
    let mut constant = 0.0;
    // Each distinct rest, in order: the index in `flat` of its first term,
    // the sum of the coefficients of its terms, and whether it has several.
    let mut collected: Vec<(usize, f64, bool)> = Vec::new();
    for (k, t) in flat.iter().enumerate() {
        let (c, rest) = Rest::of(t);
        if rest.is_one() {
            constant += c;
            continue;
        }
        match collected.binary_search_by(|(i, ..)| Rest::of(&flat[*i]).1.cmp(rest)) {
            Ok(i) => {
                collected[i].1 += c;
                collected[i].2 = true;
            }
            Err(i) => collected.insert(i, (k, c, false)),
        }
    }
    let mut out: Vec<Expr> = Vec::with_capacity(collected.len() + 1);
    if constant != 0.0 {
        out.push(Expr::Num(constant));
    }
    for (k, c, several) in collected {
        let t = std::mem::take(&mut flat[k]);
        // A term alone keeps its coefficient: in canonical form it is
        // already what `simplify_mul` would make of coefficient and rest.
        if !several && c != 0.0 && c != 1.0 && t.is_canonical() {
            out.push(t);
            continue;
        }
        let (_, rest) = split_coeff(t);
        // `x - x` is 0 only where x is a number: an undefined constant stays
        // (as `0*x`), so that evaluation still reports it.
        if c == 0.0 && !is_undefined_constant(&rest) {
            continue;
        }
        if c == 1.0 {
            out.push(rest);
        } else {
            out.push(simplify_mul(vec![Expr::Num(c), rest]));
        }
    }
    out.sort_by(|a, b| a.total_cmp(b));
    match out.len() {
        0 => Expr::Num(0.0),
        1 => out.pop().unwrap_or(Expr::Num(0.0)),
        _ => Expr::Add(out),
    }
}

fn split_pow(mut f: Expr) -> (Expr, Expr) {
    match &mut f {
        Expr::Pow(b, e) => (std::mem::take(&mut **b), std::mem::take(&mut **e)),
        _ => (f, Expr::Num(1.0)),
    }
}

fn pow_base(f: &Expr) -> &Expr {
    match f {
        Expr::Pow(b, _) => b,
        other => other,
    }
}

fn simplify_mul(factors: Vec<Expr>) -> Expr {
    let mut flat = Vec::with_capacity(factors.len());
    for f in factors {
        into_operands(f, &mut flat, false);
    }
    let mut coeff = 1.0;
    // Each distinct base, in order: its first factor, kept whole, and the
    // exponents of the further factors of that base.
    let mut collected: Vec<(Expr, Vec<Expr>)> = Vec::new();
    for f in flat {
        if let Expr::Num(x) = f {
            coeff *= x;
            continue;
        }
        match collected.binary_search_by(|(b, _)| pow_base(b).total_cmp(pow_base(&f))) {
            Ok(i) => collected[i].1.push(split_pow(f).1),
            Err(i) => collected.insert(i, (f, Vec::new())),
        }
    }
    // 0*x is 0 only where x is a number: an undefined constant factor
    // (`0*(1/0)`, `0*ln(0)`) keeps the product, which evaluates to NaN.
    let mut out: Vec<Expr> = Vec::with_capacity(collected.len() + 1);
    for (first, more) in collected {
        let mut p = if more.is_empty() {
            // `simplify_pow(base, exponent)` of a factor alone: the factor
            // itself where no rule applies to the power.
            match &first {
                Expr::Pow(b, e) if !canonical_power(b, e) => {
                    let (base, exp) = split_pow(first);
                    simplify_pow(base, exp)
                }
                _ => first,
            }
        } else {
            let (base, e0) = split_pow(first);
            let exps: Vec<Expr> = std::iter::once(e0).chain(more).collect();
            if undefined_factor(&base, &exps) {
                // x * x^-1 is 1 only for a number x.
                for e in exps {
                    match simplify_pow(base.clone(), e) {
                        Expr::Num(x) => coeff *= x,
                        other => out.push(other),
                    }
                }
                continue;
            }
            simplify_pow(base, simplify_add(exps))
        };
        match &mut p {
            Expr::Num(x) => coeff *= *x,
            Expr::Mul(inner) => {
                // (a*b)^n distributed: may carry a numeric factor.
                for g in inner.drain(..) {
                    match g {
                        Expr::Num(x) => coeff *= x,
                        other => out.push(other),
                    }
                }
            }
            _ => out.push(p),
        }
    }
    if coeff == 0.0 && !out.iter().any(is_undefined_constant) {
        return Expr::Num(0.0);
    }
    out.sort_by(|a, b| a.total_cmp(b));
    // A second pass is needed when distribution produced factors that
    // collect with existing ones, e.g. x * (x*y)^2.
    // Bases are compared as the collection above compares them: with `==`,
    // `0^a * (-0)^a` (equal bases that never collect) recursed without end.
    let needs_pass = out.windows(2).any(|w| {
        pow_base(&w[0]).total_cmp(pow_base(&w[1])) == Ordering::Equal
            && !is_undefined_constant(&w[0])
            && !is_undefined_constant(&w[1])
    });
    if needs_pass {
        let mut again = out;
        again.push(Expr::Num(coeff));
        return simplify_mul(again);
    }
    if out.is_empty() {
        return Expr::Num(coeff);
    }
    // A number times a sum is distributed (c*(a + b) = c*a + c*b), so that
    // negated sums collect with their neighbours.
    if out.len() == 1 && coeff != 1.0 {
        if let Expr::Add(terms) = &out[0] {
            return simplify_add(terms.iter().map(|t| simplify_mul(vec![Expr::Num(coeff), t.clone()])).collect());
        }
    }
    if coeff != 1.0 {
        out.insert(0, Expr::Num(coeff));
    }
    if out.len() == 1 {
        return out.pop().unwrap_or(Expr::Num(1.0));
    }
    Expr::Mul(out)
}

fn simplify_pow(mut b: Expr, e: Expr) -> Expr {
    if let Expr::Num(ev) = e {
        if ev == 0.0 {
            // x^0 = 1 for every x, NaN included (IEEE pow, as evaluation).
            return Expr::Num(1.0);
        }
        if ev == 1.0 {
            return b;
        }
        if let Expr::Num(bv) = b {
            let r = powf(bv, ev);
            if r.is_finite() {
                return Expr::Num(r);
            }
            return Expr::Pow(Box::new(Expr::Num(bv)), Box::new(Expr::Num(ev)));
        }
        let integer = ev == ev.trunc();
        match &mut b {
            // (x^a)^n = x^(a n) holds for integer n.
            Expr::Pow(inner_b, inner_e) if integer => {
                let (ib, ie) = (std::mem::take(&mut **inner_b), std::mem::take(&mut **inner_e));
                return simplify_pow(ib, simplify_mul(vec![ie, Expr::Num(ev)]));
            }
            // (x*y)^n = x^n * y^n for integer n.
            Expr::Mul(fs) if integer => {
                return simplify_mul(fs.drain(..).map(|f| simplify_pow(f, Expr::Num(ev))).collect());
            }
            _ => return Expr::Pow(Box::new(b), Box::new(Expr::Num(ev))),
        }
    }
    if let Expr::Num(bv) = b {
        if bv == 1.0 {
            return Expr::Num(1.0);
        }
    }
    Expr::Pow(Box::new(b), Box::new(e))
}

/// Formats a number so that it reads back exactly.
pub fn fmt_num(x: f64) -> String {
    if x == x.trunc() && x.abs() < 1e15 {
        format!("{}", x as i64)
    } else {
        format!("{x:?}")
    }
}

fn prec(e: &Expr) -> u8 {
    match e {
        Expr::Add(_) => 1,
        Expr::Mul(_) => 2,
        Expr::Num(x) if *x < 0.0 => 2,
        Expr::Pow(..) => 4,
        _ => 5,
    }
}

/// `e` in parentheses when its precedence is below `min`.
struct Wrap<'e>(&'e Expr, u8);

impl fmt::Display for Wrap<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if prec(self.0) < self.1 {
            write!(f, "({})", self.0)
        } else {
            write!(f, "{}", self.0)
        }
    }
}

/// Writes `parts` joined by `*`, each wrapped at product precedence.
fn write_product(f: &mut fmt::Formatter<'_>, parts: &[std::borrow::Cow<'_, Expr>]) -> fmt::Result {
    for (i, x) in parts.iter().enumerate() {
        if i > 0 {
            f.write_str("*")?;
        }
        write!(f, "{}", Wrap(x, 3))?;
    }
    Ok(())
}

impl fmt::Display for Expr {
    /// Infix form in the model language itself, so a printed entry can be
    /// pasted back into a model file.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use std::borrow::Cow;
        let Some(_level) = DepthGuard::enter() else { return write!(f, "...") };
        match self {
            Expr::Num(x) => write!(f, "{}", fmt_num(*x)),
            Expr::Sym(n) => write!(f, "{n}"),
            Expr::Add(v) => {
                for (i, t) in v.iter().enumerate() {
                    let (c, _) = Rest::of(t);
                    if i == 0 {
                        write!(f, "{}", Wrap(t, 1))?;
                    } else if c < 0.0 {
                        let (c, rest) = split_coeff(t.clone());
                        let pos = simplify_mul(vec![Expr::Num(-c), rest]);
                        write!(f, " - {}", Wrap(&pos, 2))?;
                    } else {
                        write!(f, " + {}", Wrap(t, 1))?;
                    }
                }
                Ok(())
            }
            Expr::Mul(v) => {
                let mut num: Vec<Cow<Expr>> = Vec::new();
                let mut den: Vec<Cow<Expr>> = Vec::new();
                let mut sign = "";
                for x in v {
                    match x {
                        Expr::Num(c) if *c == -1.0 => sign = "-",
                        Expr::Num(c) if *c < 0.0 => {
                            sign = "-";
                            num.push(Cow::Owned(Expr::Num(-c)));
                        }
                        Expr::Pow(b, e) if e.as_num().is_some_and(|n| n < 0.0) => {
                            den.push(Cow::Owned(simplify_pow((**b).clone(), Expr::Num(-e.as_num().unwrap_or(1.0)))))
                        }
                        other => num.push(Cow::Borrowed(other)),
                    }
                }
                f.write_str(sign)?;
                if num.is_empty() {
                    f.write_str("1")?;
                } else {
                    write_product(f, &num)?;
                }
                if !den.is_empty() {
                    if den.len() > 1 {
                        f.write_str("/(")?;
                        write_product(f, &den)?;
                        f.write_str(")")?;
                    } else {
                        f.write_str("/")?;
                        write_product(f, &den)?;
                    }
                }
                Ok(())
            }
            Expr::Pow(b, e) => write!(f, "{}^{}", Wrap(b, 5), Wrap(e, 5)),
            Expr::Call(g, args) => {
                write!(f, "{}(", g.name())?;
                for (i, a) in args.iter().enumerate() {
                    if i > 0 {
                        write!(f, ", ")?;
                    }
                    write!(f, "{a}")?;
                }
                write!(f, ")")
            }
        }
    }
}

// ---------------------------------------------------------------- parsing

/// The deepest nesting [`parse`] accepts. Every parenthesis, sign prefix,
/// power and function call opens one level; 256 is far beyond any physical
/// expression (the shipped models nest at most 4 deep) and keeps the
/// recursive parser and every recursive walk of the resulting tree
/// ([`Expr::simplify`], [`Expr::diff`], printing) within a few hundred
/// stack frames.
pub const MAX_NESTING: usize = 256;

/// The smallest positive normal f64 (about 2.2e-308): smaller magnitudes
/// are subnormal, lose precision and make `1/x` overflow.
pub const MIN_NORMAL: f64 = f64::MIN_POSITIVE;

/// A parse or resolution error at a byte range of the expression text.
#[derive(Clone, Debug, PartialEq)]
pub struct ExprError {
    /// Byte range in the expression text.
    pub span: Range<usize>,
    /// What is wrong and what was expected.
    pub message: String,
}

/// Parses a decimal number as written in a model file or a `--set`
/// option: finite, and either 0 or a normal f64. A literal beyond the f64
/// range (`1e999`) or below the normal range (`1e-400`, `1e-310`) is an
/// error rather than a silent `inf`, `0` or subnormal value.
pub fn parse_number(text: &str) -> Result<f64, String> {
    let t = text.trim();
    let v: f64 = t.parse().map_err(|_| format!("malformed number '{t}'"))?;
    if v.is_nan() || (v.is_infinite() && !t.bytes().any(|c| c.is_ascii_digit())) {
        return Err(format!("'{t}' is not a finite number"));
    }
    if v.is_infinite() {
        return Err(format!("number '{t}' is beyond the f64 range (largest about 1.8e308)"));
    }
    let mantissa = t.split(['e', 'E']).next().unwrap_or("");
    if v == 0.0 && mantissa.bytes().any(|c| (b'1'..=b'9').contains(&c)) {
        return Err(format!("number '{t}' underflows to 0 (the smallest normal f64 is about 2.2e-308)"));
    }
    if v != 0.0 && !v.is_normal() {
        return Err(format!(
            "number '{t}' is subnormal (below the smallest normal f64, about 2.2e-308): too small to compute with; write 0 for zero"
        ));
    }
    Ok(v)
}

#[derive(Clone, Debug, PartialEq)]
enum Tok {
    Num(f64),
    Ident(String),
    Op(char),
    /// A single-quoted text (the profile arguments of `conicity`).
    Str(String),
}

fn tokenize(s: &str) -> Result<Vec<(Tok, Range<usize>)>, ExprError> {
    let b = s.as_bytes();
    let mut i = 0;
    let mut out = Vec::new();
    while i < b.len() {
        let c = b[i] as char;
        if c.is_ascii_whitespace() {
            i += 1;
        } else if c.is_ascii_digit() || (c == '.' && i + 1 < b.len() && (b[i + 1] as char).is_ascii_digit()) {
            let start = i;
            while i < b.len() && ((b[i] as char).is_ascii_digit() || b[i] == b'.') {
                i += 1;
            }
            if i < b.len() && (b[i] == b'e' || b[i] == b'E') {
                let save = i;
                i += 1;
                if i < b.len() && (b[i] == b'+' || b[i] == b'-') {
                    i += 1;
                }
                if i < b.len() && (b[i] as char).is_ascii_digit() {
                    while i < b.len() && (b[i] as char).is_ascii_digit() {
                        i += 1;
                    }
                } else {
                    i = save;
                }
            }
            let v = parse_number(&s[start..i]).map_err(|message| ExprError { span: start..i, message })?;
            out.push((Tok::Num(v), start..i));
        } else if c.is_ascii_alphabetic() || c == '_' {
            let start = i;
            while i < b.len() && ((b[i] as char).is_ascii_alphanumeric() || b[i] == b'_') {
                i += 1;
            }
            out.push((Tok::Ident(s[start..i].to_string()), start..i));
        } else if c == '\'' {
            let start = i;
            let Some(len) = s[i + 1..].find('\'') else {
                return Err(ExprError {
                    span: start..s.len(),
                    message: "unterminated quoted text: missing \"'\"".into(),
                });
            };
            out.push((Tok::Str(s[i + 1..i + 1 + len].to_string()), start..i + 2 + len));
            i += len + 2;
        } else if "+-*/^(),".contains(c) {
            if c == '*' && i + 1 < b.len() && b[i + 1] == b'*' {
                out.push((Tok::Op('^'), i..i + 2));
                i += 2;
            } else {
                out.push((Tok::Op(c), i..i + 1));
                i += 1;
            }
        } else {
            let len = s[i..].chars().next().map(|ch| ch.len_utf8()).unwrap_or(1);
            return Err(ExprError {
                span: i..i + len,
                message: format!("unexpected character '{}' in expression", &s[i..i + len]),
            });
        }
    }
    Ok(out)
}

/// What a name in an expression refers to, as decided by the caller.
#[derive(Clone, Debug, PartialEq)]
pub enum NameKind {
    /// Keep as a symbol.
    Symbol,
    /// Replace by this expression (e.g. a named constant such as `pi`).
    Value(Expr),
}

/// An argument of a load-time function call, with its span in the text.
#[derive(Clone, Debug, PartialEq)]
pub enum CallArg {
    /// A quoted text.
    Text(String, Range<usize>),
    /// A constant number (an expression without names other than constants).
    Value(f64, Range<usize>),
}

/// Evaluates a load-time function call (`func`, its arguments, the span of
/// its name) to an expression, or reports an error at a span.
pub type LoadCall<'a> = dyn Fn(Func, &[CallArg], Range<usize>) -> Result<Expr, ExprError> + 'a;

/// Parses `src` into a raw expression; `resolve` classifies each name and
/// returns `Err(message)` for an unknown one, which is reported at its span.
///
/// Besides the grammar, the parser checks what can be known without the
/// parameters' values, each at the span of the offending text: nesting at
/// most [`MAX_NESTING`] levels; number literals finite and normal
/// ([`parse_number`]); and every part made of numbers only (a sub-expression
/// without symbols, and the numeric terms of a sum or factors of a product)
/// evaluating to a number: `0/0`, `sqrt(-1)` or `ln(0)*0` are NaN, and
/// `1/0`, `1e200*1e200` or `exp(1000)` are infinite although no input is
/// (only the named constant `inf` may make a value infinite).
///
/// Load-time functions (`conicity`) are refused: see [`parse_with`].
pub fn parse(src: &str, resolve: &dyn Fn(&str) -> Result<NameKind, String>) -> Result<Expr, ExprError> {
    let refuse = |f: Func, _: &[CallArg], span: Range<usize>| -> Result<Expr, ExprError> {
        Err(ExprError {
            span,
            message: format!("{}(...) is evaluated when a model is loaded and cannot be used here", f.name()),
        })
    };
    parse_with(src, resolve, &refuse)
}

/// [`parse`] with `load` evaluating the load-time function calls.
pub fn parse_with(
    src: &str,
    resolve: &dyn Fn(&str) -> Result<NameKind, String>,
    load: &LoadCall,
) -> Result<Expr, ExprError> {
    let toks = tokenize(src)?;
    if toks.is_empty() {
        return Err(ExprError { span: 0..src.len(), message: "empty expression".into() });
    }
    let mut p = Parser { toks: &toks, pos: 0, src, depth: 0, resolve, load };
    let node = p.expr()?;
    if p.pos < toks.len() {
        let (t, span) = &toks[p.pos];
        let what = match t {
            Tok::Op(c) => format!("'{c}'"),
            Tok::Num(_) => "a number".into(),
            Tok::Ident(n) => format!("'{n}'"),
            Tok::Str(t) => format!("text '{t}'"),
        };
        return Err(ExprError {
            span: span.clone(),
            message: format!("unexpected {what}: expected an operator or the end of the expression"),
        });
    }
    if !node.inf_input && may_overflow_when_folded(&toks) {
        // Simplification multiplies numbers across parentheses
        // (`1e200*(1e200*y)` has the coefficient 1e400): check the folded form.
        if let Some(x) = first_non_finite_number(&node.e.simplify()) {
            return Err(ExprError {
                span: 0..src.len(),
                message: format!(
                    "the numbers in this expression combine to {}: a coefficient beyond the f64 range (about 1.8e308)",
                    fmt_num(x)
                ),
            });
        }
    }
    Ok(node.e)
}

/// Whether folding the literals of an expression could leave the f64
/// range: the product of all magnitudes above 1 exceeds 1e300, or a power
/// may multiply them.
fn may_overflow_when_folded(toks: &[(Tok, Range<usize>)]) -> bool {
    let mut log10 = 0.0;
    let mut power = false;
    for (t, _) in toks {
        match t {
            Tok::Num(x) if x.abs() > 1.0 => log10 += x.abs().log10(),
            Tok::Op('^') => power = true,
            _ => {}
        }
    }
    log10 > 300.0 || (power && log10 > 0.0)
}

/// The first non-finite number in the tree, if any (iterative).
fn first_non_finite_number(e: &Expr) -> Option<f64> {
    let mut stack = vec![e];
    while let Some(e) = stack.pop() {
        match e {
            Expr::Num(x) if !x.is_finite() => return Some(*x),
            Expr::Num(_) | Expr::Sym(_) => {}
            Expr::Add(v) | Expr::Mul(v) | Expr::Call(_, v) => stack.extend(v.iter()),
            Expr::Pow(b, x) => {
                stack.push(b);
                stack.push(x);
            }
        }
    }
    None
}

/// A parsed sub-expression with what the checks need: its value when it
/// holds no symbol, and whether an infinite constant (`inf`) feeds it.
struct Node {
    e: Expr,
    value: Option<f64>,
    inf_input: bool,
}

impl Node {
    fn sym(e: Expr) -> Node {
        Node { e, value: None, inf_input: false }
    }
}

struct Parser<'a> {
    toks: &'a [(Tok, Range<usize>)],
    pos: usize,
    src: &'a str,
    depth: usize,
    resolve: &'a dyn Fn(&str) -> Result<NameKind, String>,
    load: &'a LoadCall<'a>,
}

/// A running sum or product of the numeric operands of one `Add` or `Mul`,
/// as evaluation combines them.
struct Fold {
    acc: f64,
    inf_input: bool,
    all_numbers: bool,
}

impl Parser<'_> {
    fn peek_op(&self) -> Option<char> {
        match self.toks.get(self.pos) {
            Some((Tok::Op(c), _)) => Some(*c),
            _ => None,
        }
    }
    fn end_span(&self) -> Range<usize> {
        self.src.len()..self.src.len()
    }
    /// The source span from token `first` to the last token consumed.
    fn span_from(&self, first: usize) -> Range<usize> {
        let start = self.toks.get(first).map(|t| t.1.start).unwrap_or(self.src.len());
        let end = self.pos.checked_sub(1).and_then(|i| self.toks.get(i)).map(|t| t.1.end).unwrap_or(start);
        start..end.max(start)
    }
    /// The error for a numbers-only part whose value is not a number.
    fn check_value(&self, value: f64, inf_input: bool, first: usize) -> Result<(), ExprError> {
        let span = self.span_from(first);
        let text = self.src.get(span.clone()).unwrap_or("").trim();
        if value.is_nan() {
            return Err(ExprError {
                span,
                message: format!(
                    "'{text}' is not a number (NaN: 0/0, 0*inf, inf-inf or a function outside its domain)"
                ),
            });
        }
        if value.is_infinite() && !inf_input {
            return Err(ExprError {
                span,
                message: format!(
                    "'{text}' is infinite: it divides by zero or exceeds the f64 range (about 1.8e308); write 'inf' if an infinite value is meant"
                ),
            });
        }
        Ok(())
    }
    /// Adds one operand to a running sum or product and checks the result.
    fn fold(&self, f: &mut Fold, n: &Node, first: usize, op: fn(f64, f64) -> f64) -> Result<(), ExprError> {
        match n.value {
            Some(x) => {
                f.acc = op(f.acc, x);
                f.inf_input |= n.inf_input;
                self.check_value(f.acc, f.inf_input, first)
            }
            None => {
                f.all_numbers = false;
                f.inf_input |= n.inf_input;
                Ok(())
            }
        }
    }
    fn expr(&mut self) -> Result<Node, ExprError> {
        let first = self.pos;
        let t = self.term()?;
        let mut fold = Fold { acc: 0.0, inf_input: false, all_numbers: true };
        self.fold(&mut fold, &t, first, |a, b| a + b)?;
        let mut terms = vec![t.e];
        while let Some(c @ ('+' | '-')) = self.peek_op() {
            self.pos += 1;
            let mut t = self.term()?;
            if c == '-' {
                t = Node { e: Expr::Mul(vec![Expr::Num(-1.0), t.e]), value: t.value.map(|x| -x), ..t };
            }
            self.fold(&mut fold, &t, first, |a, b| a + b)?;
            terms.push(t.e);
        }
        let e = if terms.len() == 1 { terms.pop().unwrap_or(Expr::Num(0.0)) } else { Expr::Add(terms) };
        Ok(Node { e, value: fold.all_numbers.then_some(fold.acc), inf_input: fold.inf_input })
    }
    fn term(&mut self) -> Result<Node, ExprError> {
        let first = self.pos;
        let f = self.unary()?;
        let mut fold = Fold { acc: 1.0, inf_input: false, all_numbers: true };
        self.fold(&mut fold, &f, first, |a, b| a * b)?;
        let mut factors = vec![f.e];
        while let Some(c @ ('*' | '/')) = self.peek_op() {
            let op = self.pos;
            self.pos += 1;
            let mut f = self.unary()?;
            if c == '/' && f.value.is_some_and(|x| !powf(x, -1.0).is_finite()) && !f.inf_input {
                let span = self.span_from(op);
                let text = self.src.get(span.clone()).unwrap_or("").trim();
                return Err(ExprError {
                    span,
                    message: format!("'{text}' divides by zero; write 'inf' if an infinite value is meant"),
                });
            }
            if c == '/' {
                f = Node {
                    e: Expr::Pow(Box::new(f.e), Box::new(Expr::Num(-1.0))),
                    value: f.value.map(|x| powf(x, -1.0)),
                    ..f
                };
            }
            self.fold(&mut fold, &f, first, |a, b| a * b)?;
            factors.push(f.e);
        }
        let e = if factors.len() == 1 { factors.pop().unwrap_or(Expr::Num(1.0)) } else { Expr::Mul(factors) };
        Ok(Node { e, value: fold.all_numbers.then_some(fold.acc), inf_input: fold.inf_input })
    }
    /// Every level of nesting passes through here once: the depth check.
    fn unary(&mut self) -> Result<Node, ExprError> {
        if self.depth >= MAX_NESTING {
            let span = self.toks.get(self.pos).map(|t| t.1.clone()).unwrap_or(self.end_span());
            return Err(ExprError {
                span,
                message: format!(
                    "expression nested deeper than {MAX_NESTING} levels (each parenthesis, sign, power and function call opens one)"
                ),
            });
        }
        self.depth += 1;
        let r = self.unary_inner();
        self.depth -= 1;
        r
    }
    fn unary_inner(&mut self) -> Result<Node, ExprError> {
        match self.peek_op() {
            Some('-') => {
                self.pos += 1;
                let n = self.unary()?;
                Ok(Node { e: Expr::Mul(vec![Expr::Num(-1.0), n.e]), value: n.value.map(|x| -x), ..n })
            }
            Some('+') => {
                self.pos += 1;
                self.unary()
            }
            _ => self.power(),
        }
    }
    fn power(&mut self) -> Result<Node, ExprError> {
        let first = self.pos;
        let base = self.atom()?;
        if self.peek_op() == Some('^') {
            self.pos += 1;
            let exp = self.unary()?;
            let value = match (base.value, exp.value) {
                (Some(b), Some(x)) => Some(powf(b, x)),
                _ => None,
            };
            let inf_input = base.inf_input || exp.inf_input;
            if let Some(v) = value {
                self.check_value(v, inf_input, first)?;
            }
            return Ok(Node { e: Expr::Pow(Box::new(base.e), Box::new(exp.e)), value, inf_input });
        }
        Ok(base)
    }
    fn atom(&mut self) -> Result<Node, ExprError> {
        let first = self.pos;
        let Some((tok, span)) = self.toks.get(self.pos).cloned() else {
            return Err(ExprError {
                span: self.end_span(),
                message: "expression ends early: expected a number, a name or '('".into(),
            });
        };
        self.pos += 1;
        match tok {
            Tok::Num(v) => Ok(Node { e: Expr::Num(v), value: Some(v), inf_input: false }),
            Tok::Op('(') => {
                let e = self.expr()?;
                if self.peek_op() != Some(')') {
                    let sp = self.toks.get(self.pos).map(|t| t.1.clone()).unwrap_or(self.end_span());
                    return Err(ExprError {
                        span: sp,
                        message: format!("expected ')' to close the '(' at offset {}", span.start),
                    });
                }
                self.pos += 1;
                Ok(e)
            }
            Tok::Op(c) => {
                Err(ExprError { span, message: format!("unexpected '{c}': expected a number, a name or '('") })
            }
            Tok::Str(_) => {
                Err(ExprError { span, message: "a quoted text can only be an argument of conicity(...)".into() })
            }
            Tok::Ident(name) => {
                if self.peek_op() == Some('(') {
                    let Some(func) = Func::from_name(&name) else {
                        let names: Vec<&str> = Func::ALL.iter().map(|f| f.name()).collect();
                        return Err(ExprError {
                            span,
                            message: format!("unknown function '{name}'; known functions: {}", names.join(", ")),
                        });
                    };
                    self.pos += 1;
                    if func.is_load_time() {
                        // Evaluated now: a constant, like a parameter's value.
                        let e = self.load_call(func, &name, span)?;
                        let value = if e.has_symbols() { None } else { e.eval(&|_| None).ok() };
                        let inf_input = value.is_some_and(f64::is_infinite);
                        return Ok(Node { e, value, inf_input });
                    }
                    let mut args = Vec::new();
                    if self.peek_op() != Some(')') {
                        loop {
                            args.push(self.expr()?);
                            match self.peek_op() {
                                Some(',') => self.pos += 1,
                                Some(')') => break,
                                _ => {
                                    let sp = self.toks.get(self.pos).map(|t| t.1.clone()).unwrap_or(self.end_span());
                                    return Err(ExprError {
                                        span: sp,
                                        message: format!("expected ',' or ')' in the arguments of {name}"),
                                    });
                                }
                            }
                        }
                    }
                    self.pos += 1;
                    if args.len() != func.arity() {
                        return Err(ExprError {
                            span,
                            message: format!("{name} takes {} argument(s), got {}", func.arity(), args.len()),
                        });
                    }
                    let inf_input = args.iter().any(|a| a.inf_input);
                    let values: Option<Vec<f64>> = args.iter().map(|a| a.value).collect();
                    let value = match values {
                        Some(vals) => {
                            let v = func
                                .apply(&vals)
                                .map_err(|message| ExprError { span: self.span_from(first), message })?;
                            self.check_value(v, inf_input, first)?;
                            Some(v)
                        }
                        None => None,
                    };
                    return Ok(Node { e: Expr::Call(func, args.into_iter().map(|a| a.e).collect()), value, inf_input });
                }
                match (self.resolve)(&name) {
                    Ok(NameKind::Symbol) => Ok(Node::sym(Expr::Sym(name))),
                    Ok(NameKind::Value(e)) => {
                        let value = if e.has_symbols() { None } else { e.eval(&|_| None).ok() };
                        let inf_input = value.is_some_and(f64::is_infinite);
                        Ok(Node { e, value, inf_input })
                    }
                    Err(message) => Err(ExprError { span, message }),
                }
            }
        }
    }
}

impl Parser<'_> {
    /// The arguments of a load-time call (after its '('): quoted texts or
    /// constant expressions, then the caller's evaluation.
    fn load_call(&mut self, func: Func, name: &str, span: Range<usize>) -> Result<Expr, ExprError> {
        let mut args = Vec::new();
        loop {
            match self.toks.get(self.pos).cloned() {
                Some((Tok::Str(t), sp)) => {
                    self.pos += 1;
                    args.push(CallArg::Text(t, sp));
                }
                Some((_, sp)) => {
                    let start = sp.start;
                    let e = self.expr()?.e.simplify();
                    let end = self.toks.get(self.pos.saturating_sub(1)).map_or(start, |t| t.1.end);
                    let v = e.eval(&|_| None).map_err(|_| ExprError {
                        span: start..end,
                        message: format!(
                            "the arguments of {name} must be constant numbers or quoted texts (it is evaluated when \
                             the model is loaded)"
                        ),
                    })?;
                    args.push(CallArg::Value(v, start..end));
                }
                None => return Err(ExprError { span: self.end_span(), message: format!("{name}(...) is not closed") }),
            }
            match self.peek_op() {
                Some(',') => self.pos += 1,
                Some(')') => {
                    self.pos += 1;
                    break;
                }
                _ => {
                    let sp = self.toks.get(self.pos).map(|t| t.1.clone()).unwrap_or(self.end_span());
                    return Err(ExprError {
                        span: sp,
                        message: format!("expected ',' or ')' in the arguments of {name}"),
                    });
                }
            }
        }
        if args.len() != func.arity() {
            return Err(ExprError {
                span,
                message: format!("{name} takes {} argument(s), got {}", func.arity(), args.len()),
            });
        }
        (self.load)(func, &args, span)
    }
}

// ------------------------------------------------------- linear extraction

/// An expression split into `constant + sum_k coeff_k * x_k` over the
/// variables `x_k`, each coefficient free of every variable.
#[derive(Clone, Debug, PartialEq)]
pub struct Linear {
    /// The part free of every variable (`0` for a force without preload).
    pub constant: Expr,
    /// `(variable, coefficient)` for each variable with a non-zero coefficient.
    pub terms: Vec<(String, Expr)>,
}

/// Why an expression is not linear in the given variables.
#[derive(Clone, Debug, PartialEq)]
pub struct NonLinear {
    /// The variable whose coefficient is not free of the variables.
    pub variable: String,
    /// That coefficient (or the whole expression when it cannot be differentiated).
    pub coefficient: Expr,
}

/// Extracts the linear coefficients of `e` in `vars` by exact
/// differentiation; the expression is linear when no coefficient depends on
/// any of `vars`.
pub fn linear_in(e: &Expr, vars: &[&str]) -> Result<Linear, NonLinear> {
    let e = e.simplify();
    // A variable that does not occur has the coefficient 0.
    let present = e.symbols();
    let mut terms = Vec::new();
    for v in vars.iter().filter(|v| present.contains(**v)) {
        let c = match e.diff(v) {
            Ok(c) => c,
            Err(_) => return Err(NonLinear { variable: v.to_string(), coefficient: e.clone() }),
        };
        if c.depends_on_any(vars) {
            return Err(NonLinear { variable: v.to_string(), coefficient: c });
        }
        if !c.is_zero() {
            terms.push((v.to_string(), c));
        }
    }
    let zeros: BTreeMap<String, Expr> = vars.iter().map(|v| (v.to_string(), Expr::Num(0.0))).collect();
    let constant = e.substitute(&zeros);
    Ok(Linear { constant, terms })
}

// --------------------------------------------------- compiled evaluation

/// An expression with symbols resolved to slots, for repeated fast
/// evaluation at run time: slot `i` reads `values[i]`.
#[derive(Clone, Debug)]
pub enum Compiled {
    /// A number.
    Num(f64),
    /// `values[i]`.
    Slot(usize),
    /// Sum, evaluated left to right.
    Add(Vec<Compiled>),
    /// Product, evaluated left to right.
    Mul(Vec<Compiled>),
    /// Integer power (`powi`), for exponents up to 64 in magnitude.
    PowI(Box<Compiled>, i32),
    /// General power (`powf`).
    Pow(Box<Compiled>, Box<Compiled>),
    /// A built-in function call.
    Call(Func, Vec<Compiled>),
}

impl Compiled {
    /// Resolves every symbol through `slot`; `Err(name)` for an unknown one.
    pub fn new(e: &Expr, slot: &dyn Fn(&str) -> Option<usize>) -> Result<Compiled, String> {
        Ok(match e {
            Expr::Num(x) => Compiled::Num(*x),
            Expr::Sym(n) => Compiled::Slot(slot(n).ok_or_else(|| n.clone())?),
            Expr::Add(v) => Compiled::Add(v.iter().map(|x| Compiled::new(x, slot)).collect::<Result<_, _>>()?),
            Expr::Mul(v) => Compiled::Mul(v.iter().map(|x| Compiled::new(x, slot)).collect::<Result<_, _>>()?),
            Expr::Pow(b, ex) => match ex.as_num() {
                Some(n) if n == n.trunc() && n.abs() <= 64.0 => {
                    Compiled::PowI(Box::new(Compiled::new(b, slot)?), n as i32)
                }
                _ => Compiled::Pow(Box::new(Compiled::new(b, slot)?), Box::new(Compiled::new(ex, slot)?)),
            },
            Expr::Call(f, v) => Compiled::Call(*f, v.iter().map(|x| Compiled::new(x, slot)).collect::<Result<_, _>>()?),
        })
    }

    /// Evaluates with slot `i` reading `values[i]` (NaN past the end); `Err` carries a function's domain error.
    pub fn eval(&self, values: &[f64]) -> Result<f64, String> {
        Ok(match self {
            Compiled::Num(x) => *x,
            Compiled::Slot(i) => values.get(*i).copied().unwrap_or(f64::NAN),
            Compiled::Add(v) => {
                let mut s = 0.0;
                for t in v {
                    s += t.eval(values)?;
                }
                s
            }
            Compiled::Mul(v) => {
                let mut p = 1.0;
                for t in v {
                    p *= t.eval(values)?;
                }
                p
            }
            Compiled::PowI(b, n) => b.eval(values)?.powi(*n),
            Compiled::Pow(b, e) => b.eval(values)?.powf(e.eval(values)?),
            Compiled::Call(f, args) => {
                let mut vals = [0.0; MAX_ARITY];
                for (i, a) in args.iter().enumerate().take(MAX_ARITY) {
                    vals[i] = a.eval(values)?;
                }
                f.apply(&vals[..args.len().min(MAX_ARITY)])?
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(s: &str) -> Expr {
        parse(s, &|_| Ok(NameKind::Symbol)).expect("parse").simplify()
    }

    fn ev(e: &Expr, vars: &[(&str, f64)]) -> f64 {
        e.eval(&|n| vars.iter().find(|(k, _)| *k == n).map(|(_, v)| *v)).expect("eval")
    }

    #[test]
    fn precedence_and_associativity() {
        assert_eq!(ev(&p("1 + 2*3^2"), &[]), 19.0);
        assert_eq!(ev(&p("-2^2"), &[]), -4.0);
        assert_eq!(ev(&p("2^3^2"), &[]), 512.0);
        assert_eq!(ev(&p("8/2/2"), &[]), 2.0);
        assert_eq!(ev(&p("10 - 3 - 2"), &[]), 5.0);
        assert_eq!(ev(&p("2**3"), &[]), 8.0);
        assert!((ev(&p("sqrt(2)*sqrt(2)"), &[]) - 2.0).abs() < 1e-15);
        assert!((ev(&p("1.5e-3 * 2E3"), &[]) - 3.0).abs() < 1e-15);
    }

    #[test]
    fn collects_like_terms_and_factors() {
        assert_eq!(p("2*x + 3*x"), p("5*x"));
        assert_eq!(p("x*x^2/x"), p("x^2"));
        assert_eq!(p("x - x"), Expr::Num(0.0));
        assert_eq!(p("(a*b)^2 / (a*b^2)"), p("a"));
        assert_eq!(p("a*b + b*a"), p("2*b*a"));
        assert_eq!(p("0*y + 1*z"), p("z"));
        assert_eq!(p("-(a - b) + a"), p("b"));
        assert_eq!(p("2*(x + y) - 2*y"), p("2*x"));
    }

    #[test]
    fn display_round_trips() {
        for s in
            ["-2*f22*(dy/v - psi) - 2*f23*(dpsi/v + sigma*(y - u)/(r0*l_b))", "a^-2 + sqrt(b)/(c*d) - 3", "-(x+y)^3"]
        {
            let e = p(s);
            let again = p(&e.to_string());
            assert_eq!(e, again, "{s} printed as {e}");
        }
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let e = p("a*x^3 + sin(x)*exp(2*x) + sqrt(x) - ln(x)/x + atan(x) + x^x");
        let d = e.diff("x").expect("diff");
        for &x in &[0.3, 1.1, 2.5] {
            let h = 1e-6;
            let fd = (ev(&e, &[("a", 1.7), ("x", x + h)]) - ev(&e, &[("a", 1.7), ("x", x - h)])) / (2.0 * h);
            let exact = ev(&d, &[("a", 1.7), ("x", x)]);
            assert!((fd - exact).abs() < 1e-6 * exact.abs().max(1.0), "x={x}: fd {fd} vs {exact}");
        }
    }

    #[test]
    fn seed_eq5_is_linear_with_the_right_coefficients() {
        let e = p("-2*f22*(dy/v - psi) - 2*f23*(dpsi/v + sigma*(y - u)/(r0*l_b))");
        let lin = linear_in(&e, &["y", "dy", "psi", "dpsi", "u"]).expect("linear");
        assert!(lin.constant.is_zero());
        let get = |n: &str| lin.terms.iter().find(|t| t.0 == n).map(|t| t.1.clone()).expect(n);
        assert_eq!(get("dy"), p("-2*f22/v"));
        assert_eq!(get("psi"), p("2*f22"));
        assert_eq!(get("dpsi"), p("-2*f23/v"));
        assert_eq!(get("y"), p("-2*f23*sigma/(r0*l_b)"));
        assert_eq!(get("u"), p("2*f23*sigma/(r0*l_b)"));
    }

    #[test]
    fn nonlinear_terms_are_rejected() {
        for (s, var) in [("k*y^2", "y"), ("y*psi", "y"), ("sin(psi)", "psi"), ("dy/y", "y")] {
            let err = linear_in(&p(s), &["y", "psi", "dy"]).expect_err(s);
            assert_eq!(err.variable, var, "{s}");
        }
    }

    #[test]
    fn parse_errors_point_at_the_offending_text() {
        let resolve = |n: &str| if n == "bad" { Err(format!("unknown parameter '{n}'")) } else { Ok(NameKind::Symbol) };
        let cases = [
            ("a + bad*2", 4..7),
            ("a + (b", 6..6),
            ("a $ b", 2..3),
            ("a b", 2..3),
            ("foo(a)", 0..3),
            ("sqrt(a, b)", 0..4),
            ("", 0..0),
            ("3 *", 3..3),
        ];
        for (src, span) in cases {
            let err = parse(src, &resolve).expect_err(src);
            assert_eq!(err.span, span, "{src}: {}", err.message);
        }
    }

    #[test]
    fn compiled_matches_tree_evaluation() {
        let e = p("a^2*b/(c+1) - sqrt(a)*cos(b) + a^0.5");
        let names = ["a", "b", "c"];
        let c = Compiled::new(&e, &|n| names.iter().position(|m| *m == n)).expect("compile");
        let vals = [1.3, -0.7, 2.2];
        let want = ev(&e, &[("a", 1.3), ("b", -0.7), ("c", 2.2)]);
        assert!((c.eval(&vals).expect("eval") - want).abs() < 1e-14);
    }

    /// The simplification walk without the canonical-subtree shortcut:
    /// every level rebuilt by the rules, as before the shortcut existed.
    fn by_rules(e: &Expr) -> Expr {
        match e {
            Expr::Num(_) | Expr::Sym(_) => e.clone(),
            Expr::Add(t) => simplify_add(t.iter().map(by_rules).collect()),
            Expr::Mul(f) => simplify_mul(f.iter().map(by_rules).collect()),
            Expr::Pow(b, x) => simplify_pow(by_rules(b), by_rules(x)),
            Expr::Call(g, a) => simplify_call(*g, a.iter().map(by_rules).collect()),
        }
    }

    fn subtrees<'e>(e: &'e Expr, out: &mut Vec<&'e Expr>) {
        out.push(e);
        match e {
            Expr::Num(_) | Expr::Sym(_) => {}
            Expr::Add(v) | Expr::Mul(v) | Expr::Call(_, v) => v.iter().for_each(|c| subtrees(c, out)),
            Expr::Pow(b, x) => {
                subtrees(b, out);
                subtrees(x, out);
            }
        }
    }

    /// Raw trees from a fixed pseudo-random sequence, with the numbers the
    /// rules treat specially (0, -0, 1, -1, inf, a power that overflows) and
    /// repeated symbols, so that collection, distribution and folding occur.
    fn random_tree(seed: &mut u64, depth: u32) -> Expr {
        let mut next = |n: u64| {
            *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (*seed >> 33) % n
        };
        let leaf = next(3) == 0 || depth == 0;
        if leaf {
            const NUMS: [f64; 9] = [0.0, -0.0, 1.0, -1.0, 2.0, 0.5, -3.0, f64::INFINITY, 1e300];
            return match next(2) {
                0 => Expr::Num(NUMS[next(NUMS.len() as u64) as usize]),
                _ => Expr::sym(["a", "b", "x"][next(3) as usize]),
            };
        }
        let kind = next(5);
        let n = 1 + next(3) as usize;
        let mut kids = || (0..n).map(|_| random_tree(seed, depth - 1)).collect::<Vec<_>>();
        match kind {
            0 | 1 => Expr::Add(kids()),
            2 | 3 => Expr::Mul(kids()),
            _ => {
                let mut k = kids();
                let b = k.pop().unwrap_or(Expr::Num(2.0));
                if n == 1 {
                    Expr::Call([Func::Sqrt, Func::Ln, Func::Sin][b.size() % 3], vec![b])
                } else {
                    Expr::Pow(Box::new(k.remove(0)), Box::new(b))
                }
            }
        }
    }

    /// `is_canonical` is only a shortcut: wherever it says yes, the rules
    /// give the tree back unchanged, so `simplify` (with the shortcut) and
    /// the full walk agree bit for bit; and it says yes to the simplified
    /// trees of this corpus often enough to be worth having.
    #[test]
    fn canonical_shortcut_agrees_with_the_rules() {
        let mut seed = 7u64;
        let (mut simplified, mut recognised) = (0, 0);
        for _ in 0..3000 {
            let raw = random_tree(&mut seed, 4);
            let full = by_rules(&raw);
            assert_eq!(format!("{:?}", raw.simplify()), format!("{full:?}"), "simplify of {raw:?}");
            assert_eq!(format!("{:?}", raw.clone().into_simplified()), format!("{full:?}"), "of {raw:?}");
            let mut all = Vec::new();
            subtrees(&raw, &mut all);
            subtrees(&full, &mut all);
            for t in all {
                if t.is_canonical() {
                    assert_eq!(format!("{:?}", by_rules(t)), format!("{t:?}"), "canonical {t:?}");
                }
            }
            // Non-finite numbers are left to the rules on purpose.
            let finite = {
                let mut v = Vec::new();
                subtrees(&full, &mut v);
                v.iter().all(|t| t.as_num().is_none_or(f64::is_finite))
            };
            if finite && !matches!(full, Expr::Num(_) | Expr::Sym(_)) {
                simplified += 1;
                recognised += usize::from(full.is_canonical());
            }
        }
        // All but those with an undefined part times 0 (left to the rules).
        assert!(recognised * 100 >= simplified * 98, "{recognised} of {simplified} simplified trees recognised");
        // Raw trees that look canonical but for one rule each.
        let (x, y, n) = (|| Expr::sym("x"), || Expr::sym("y"), Expr::Num);
        let pw = |b: Expr, e: Expr| Expr::Pow(Box::new(b), Box::new(e));
        let near_misses = [
            Expr::Add(vec![x(), Expr::Mul(vec![n(2.0), x()])]),
            Expr::Add(vec![Expr::Mul(vec![n(2.0), x()]), Expr::Mul(vec![n(3.0), x()])]),
            Expr::Add(vec![Expr::Mul(vec![x(), y()]), Expr::Mul(vec![n(2.0), x(), y()])]),
            Expr::Add(vec![y(), x()]),
            Expr::Add(vec![n(0.0), x()]),
            Expr::Add(vec![n(1.0), n(2.0), x()]),
            Expr::Mul(vec![x(), pw(x(), n(2.0))]),
            Expr::Mul(vec![n(2.0), Expr::Add(vec![x(), y()])]),
            Expr::Mul(vec![n(1.0), x(), y()]),
            Expr::Mul(vec![y(), x()]),
            pw(pw(x(), y()), n(2.0)),
            pw(Expr::Mul(vec![x(), y()]), n(3.0)),
            pw(n(2.0), n(3.0)),
            pw(x(), n(1.0)),
            Expr::Call(Func::Sqrt, vec![n(4.0)]),
        ];
        for t in &near_misses {
            assert!(!t.is_canonical(), "{t:?} is not canonical");
            assert_eq!(format!("{:?}", t.simplify()), format!("{:?}", by_rules(t)), "{t:?}");
        }
        for s in ["-2*f22*(dy/v - psi) - 2*f23*(dpsi/v + sigma*(y - u)/(r0*l_b))", "k*(h_c - h_b)^2 + a/(b*c)"] {
            assert!(p(s).is_canonical(), "{s}");
        }
    }

    /// The canonical forms and derivatives of 4000 pseudo-random trees are
    /// those of 3ba6353, before the shortcuts and the rewritten collection
    /// in `simplify_add` / `simplify_mul`: an FNV-1a digest of their
    /// `Debug` text, computed there with this generator.
    #[test]
    fn simplification_and_derivatives_are_unchanged() {
        let mut seed = 11u64;
        let mut h: u64 = 0xcbf29ce484222325;
        for _ in 0..4000 {
            let raw = random_tree(&mut seed, 5);
            let mut text = format!("{:?}", raw.simplify());
            if let Ok(d) = raw.simplify().diff("x") {
                text.push_str(&format!("{d:?}"));
            }
            for b in text.bytes() {
                h = (h ^ u64::from(b)).wrapping_mul(0x100000001b3);
            }
        }
        assert_eq!(h, 0xf2e3bb56353dfb87, "digest {h:#x}");
    }
}
