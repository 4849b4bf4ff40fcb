//! From parsed operations to a [`Tape`]: a hash-consed DAG with constant
//! folding and algebraic simplification, then register allocation.
//!
//! The parser calls [`Builder`] as it reads, so there is no syntax tree. Each
//! node is interned, so equal subexpressions (`x^2` twice, or `r` used three
//! times) are computed once. Rules applied while building:
//! - every operation on constants is evaluated now (with the same `f64`
//!   functions the tape uses);
//! - `a+0`, `a-0`, `a*1`, `a/1`, `a^1` → `a`; `0-a`, `a*-1` → `-a`; `--a` → `a`;
//!   `a+(-b)` → `a-b`, `a-(-b)` → `a+b`; `a*a` → `a²`; `1/a` → reciprocal;
//! - `a^c` for a constant `c`: `c = 0` → 1 (as IEEE `pow`), 2 → one multiply,
//!   other integers → `powi` (repeated multiplication), ½ → `sqrt`, −1 → reciprocal,
//!   anything else → `powf` with an immediate exponent; `e^b` → `exp(b)`;
//! - `r^(2k)` → `(x²+y²+z²)^k`, so `r^2` costs no square root and is smooth at 0;
//! - operands of `+` and `*` are put in a canonical order so `x*y` and `y*x` share;
//! - at emission, `a ± b²` becomes one instruction that squares `b` itself.
//!
//! Nothing that could change a result's value is done: `x*0` and `x-x` are
//! left alone, because they are NaN where `x` is.

use std::collections::HashMap;

use crate::dual::Scalar;
use crate::tape::{FIRST_REG, Inst, Op, Output, Reg, Tape};

/// A node index; operands always have smaller indices than their users.
pub(crate) type Id = u32;

/// A one-argument operation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(crate) enum Un {
    Neg,
    Sqrt,
    Exp,
    Ln,
    Log10,
    Sin,
    Cos,
    Tan,
    Asin,
    Acos,
    Atan,
    Sinh,
    Cosh,
    Tanh,
    Abs,
    Square,
    Recip,
    PowI(i32),
    /// `a^c` with `c` stored as `f64::to_bits`.
    PowC(u64),
}

/// A two-argument operation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(crate) enum Bin {
    Add,
    Sub,
    Mul,
    Div,
    Pow,
    Atan2,
    Min,
    Max,
    Hypot,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
enum Node {
    Var(u8),
    /// A constant as `f64::to_bits` (so nodes can be hashed).
    Const(u64),
    Un(Un, Id),
    Bin(Bin, Id, Id),
}

/// An instruction that squares one operand inside it.
#[derive(Debug, Clone, Copy)]
enum Fused {
    /// `a + b²`.
    AddSq(Id, Id),
    /// `a - b²`.
    SubSq(Id, Id),
    /// `c - b²`.
    CSubSq(f64, Id),
    /// `b² + c`.
    SqAddC(Id, f64),
}

/// The largest integer exponent compiled to `powi`.
const MAX_POWI: f64 = 1024.0;

fn eval_un<T: Scalar>(op: Un, a: T) -> T {
    match op {
        Un::Neg => -a,
        Un::Sqrt => a.sqrt(),
        Un::Exp => a.exp(),
        Un::Ln => a.ln(),
        Un::Log10 => a.log10(),
        Un::Sin => a.sin(),
        Un::Cos => a.cos(),
        Un::Tan => a.tan(),
        Un::Asin => a.asin(),
        Un::Acos => a.acos(),
        Un::Atan => a.atan(),
        Un::Sinh => a.sinh(),
        Un::Cosh => a.cosh(),
        Un::Tanh => a.tanh(),
        Un::Abs => a.abs(),
        Un::Square => a.square(),
        Un::Recip => a.recip(),
        Un::PowI(n) => a.powi(n),
        Un::PowC(c) => a.powf(f64::from_bits(c)),
    }
}

fn eval_bin<T: Scalar>(op: Bin, a: T, b: T) -> T {
    match op {
        Bin::Add => a + b,
        Bin::Sub => a - b,
        Bin::Mul => a * b,
        Bin::Div => a / b,
        Bin::Pow => a.pow(b),
        Bin::Atan2 => a.atan2(b),
        Bin::Min => a.min(b),
        Bin::Max => a.max(b),
        Bin::Hypot => a.hypot(b),
    }
}

/// Builds the expression DAG while the parser reads.
#[derive(Debug, Default)]
pub(crate) struct Builder {
    nodes: Vec<Node>,
    memo: HashMap<Node, Id>,
    /// The node x²+y²+z², once `r` has been used.
    r2: Option<Id>,
}

impl Builder {
    fn intern(&mut self, n: Node) -> Id {
        if let Some(&id) = self.memo.get(&n) {
            return id;
        }
        let id = self.nodes.len() as Id;
        self.nodes.push(n);
        self.memo.insert(n, id);
        id
    }

    fn node(&self, id: Id) -> Node {
        self.nodes[id as usize]
    }

    fn as_const(&self, id: Id) -> Option<f64> {
        match self.node(id) {
            Node::Const(bits) => Some(f64::from_bits(bits)),
            _ => None,
        }
    }

    /// The variable x (0), y (1) or z (2).
    pub fn var(&mut self, i: u8) -> Id {
        debug_assert!(i < 3);
        self.intern(Node::Var(i))
    }

    /// A constant.
    pub fn constant(&mut self, c: f64) -> Id {
        self.intern(Node::Const(c.to_bits()))
    }

    /// `r = sqrt(x² + y² + z²)`.
    pub fn r(&mut self) -> Id {
        let s = match self.r2 {
            Some(s) => s,
            None => {
                let [x, y, z] = [0, 1, 2].map(|i| self.var(i));
                let [x2, y2, z2] = [x, y, z].map(|v| self.unary(Un::Square, v));
                let xy = self.binary(Bin::Add, x2, y2);
                let s = self.binary(Bin::Add, xy, z2);
                self.r2 = Some(s);
                s
            }
        };
        self.unary(Un::Sqrt, s)
    }

    /// `op(a)`, folded and simplified.
    pub fn unary(&mut self, op: Un, a: Id) -> Id {
        if let Some(c) = self.as_const(a) {
            return self.constant(eval_un(op, c));
        }
        match (op, self.node(a)) {
            // --a → a
            (Un::Neg, Node::Un(Un::Neg, b)) => return b,
            // (-a)² → a²
            (Un::Square, Node::Un(Un::Neg, b)) => return self.unary(Un::Square, b),
            // r^(2k) → (x²+y²+z²)^k: the radicand is non-negative
            (Un::Square, Node::Un(Un::Sqrt, s)) if Some(s) == self.r2 => return s,
            (Un::PowI(n), Node::Un(Un::Sqrt, s)) if Some(s) == self.r2 && n % 2 == 0 => {
                return self.powi(s, n / 2);
            }
            _ => {}
        }
        self.intern(Node::Un(op, a))
    }

    /// `a^n` for an integer `n`.
    fn powi(&mut self, a: Id, n: i32) -> Id {
        match n {
            0 => self.constant(1.0),
            1 => a,
            2 => self.unary(Un::Square, a),
            -1 => self.unary(Un::Recip, a),
            _ => self.unary(Un::PowI(n), a),
        }
    }

    /// `a^b`, with constant exponents specialised.
    pub fn pow(&mut self, a: Id, b: Id) -> Id {
        if let Some(c) = self.as_const(b) {
            if self.as_const(a).is_none() {
                if c.fract() == 0.0 && c.abs() <= MAX_POWI {
                    // exact: |c| ≤ 1024 fits i32
                    return self.powi(a, c as i32);
                }
                if c == 0.5 {
                    return self.unary(Un::Sqrt, a);
                }
                return self.unary(Un::PowC(c.to_bits()), a);
            }
        } else if self.as_const(a) == Some(std::f64::consts::E) {
            return self.unary(Un::Exp, b);
        }
        self.binary(Bin::Pow, a, b)
    }

    /// `op(a, b)`, folded and simplified.
    pub fn binary(&mut self, op: Bin, a: Id, b: Id) -> Id {
        let (ca, cb) = (self.as_const(a), self.as_const(b));
        if let (Some(x), Some(y)) = (ca, cb) {
            return self.constant(eval_bin(op, x, y));
        }
        let neg_of = |s: &Self, id: Id| match s.node(id) {
            Node::Un(Un::Neg, inner) => Some(inner),
            _ => None,
        };
        match op {
            Bin::Add => {
                if cb == Some(0.0) {
                    return a;
                }
                if ca == Some(0.0) {
                    return b;
                }
                if let Some(nb) = neg_of(self, b) {
                    return self.binary(Bin::Sub, a, nb);
                }
                if let Some(na) = neg_of(self, a) {
                    return self.binary(Bin::Sub, b, na);
                }
            }
            Bin::Sub => {
                if cb == Some(0.0) {
                    return a;
                }
                if ca == Some(0.0) {
                    return self.unary(Un::Neg, b);
                }
                if let Some(nb) = neg_of(self, b) {
                    return self.binary(Bin::Add, a, nb);
                }
            }
            Bin::Mul => {
                if cb == Some(1.0) {
                    return a;
                }
                if ca == Some(1.0) {
                    return b;
                }
                if cb == Some(-1.0) {
                    return self.unary(Un::Neg, a);
                }
                if ca == Some(-1.0) {
                    return self.unary(Un::Neg, b);
                }
                if a == b {
                    return self.unary(Un::Square, a);
                }
            }
            Bin::Div => {
                if cb == Some(1.0) {
                    return a;
                }
                if cb == Some(-1.0) {
                    return self.unary(Un::Neg, a);
                }
                if ca == Some(1.0) {
                    return self.unary(Un::Recip, b);
                }
            }
            Bin::Pow => return self.pow_general(a, b),
            _ => {}
        }
        // canonical operand order for commutative operations
        let (a, b) = match op {
            Bin::Add | Bin::Mul | Bin::Hypot if b < a => (b, a),
            _ => (a, b),
        };
        self.intern(Node::Bin(op, a, b))
    }

    fn pow_general(&mut self, a: Id, b: Id) -> Id {
        if self.as_const(b).is_some() || self.as_const(a) == Some(std::f64::consts::E) {
            return self.pow(a, b);
        }
        self.intern(Node::Bin(Bin::Pow, a, b))
    }

    /// Allocate registers and emit the tape computing `root`.
    ///
    /// # Errors
    /// When the expression needs more registers than a [`Reg`] can index.
    pub fn finish(self, root: Id) -> Result<Tape, String> {
        let nodes = &self.nodes;
        let constant = |id: Id| match nodes[id as usize] {
            Node::Const(bits) => Some(f64::from_bits(bits)),
            _ => None,
        };
        if let Some(c) = constant(root) {
            return Ok(Tape {
                insts: Box::new([]),
                n_regs: 0,
                out: Output::Const(c),
            });
        }
        // arithmetic takes a constant operand as an immediate
        let inlines = |op: Bin| matches!(op, Bin::Add | Bin::Sub | Bin::Mul | Bin::Div);

        // `a ± b²` reads b and squares it inside the instruction (the same
        // two roundings as two instructions, one dispatch and one store fewer)
        let square_of = |id: Id| match nodes[id as usize] {
            Node::Un(Un::Square, b) => Some(b),
            _ => None,
        };
        let fused = |id: usize| -> Option<Fused> {
            match nodes[id] {
                Node::Bin(Bin::Sub, a, s) => {
                    let b = square_of(s)?;
                    Some(match constant(a) {
                        Some(c) => Fused::CSubSq(c, b),
                        None => Fused::SubSq(a, b),
                    })
                }
                Node::Bin(Bin::Add, a, s) => {
                    let (other, b) = match square_of(s) {
                        Some(b) => (a, b),
                        None => (s, square_of(a)?),
                    };
                    Some(match constant(other) {
                        Some(c) => Fused::SqAddC(b, c),
                        None => Fused::AddSq(other, b),
                    })
                }
                _ => None,
            }
        };
        // the nodes an instruction reads from registers
        let reads = |id: usize| -> [Option<Id>; 2] {
            if let Some(f) = fused(id) {
                return match f {
                    Fused::AddSq(a, b) | Fused::SubSq(a, b) => [Some(a), Some(b)],
                    Fused::CSubSq(_, b) | Fused::SqAddC(b, _) => [Some(b), None],
                };
            }
            match nodes[id] {
                Node::Un(_, a) => [Some(a), None],
                Node::Bin(op, a, b) => {
                    let reg = |o: Id| (!(inlines(op) && constant(o).is_some())).then_some(o);
                    [reg(a), reg(b)]
                }
                Node::Var(_) | Node::Const(_) => [None, None],
            }
        };

        // mark what the root needs; operands precede users, so one backward sweep
        let mut live = vec![false; nodes.len()];
        live[root as usize] = true;
        for id in (0..nodes.len()).rev() {
            if live[id] {
                for o in reads(id).into_iter().flatten() {
                    live[o as usize] = true;
                }
            }
        }
        // the nodes that become instructions, in order, and each one's last reader
        // variables are operands `VAR_REGS[i]`, read from the point itself,
        // and become an instruction only when the whole expression is one
        let root_is_var = matches!(nodes[root as usize], Node::Var(_));
        let order: Vec<usize> = (0..nodes.len())
            .filter(|&id| live[id] && (root_is_var || !matches!(nodes[id], Node::Var(_))))
            .collect();
        // schedule by depth (longest path from the variables), so independent
        // operations sit next to each other and overlap in the CPU: the tape's
        // registers live in memory, and a chain of dependent instructions costs
        // a store-to-load round trip each; fall back to parse order if that
        // would need many more registers
        let mut depth = vec![0u32; nodes.len()];
        for &id in &order {
            depth[id] = 1 + reads(id)
                .into_iter()
                .flatten()
                .map(|o| depth[o as usize])
                .max()
                .unwrap_or(0);
        }
        let mut by_depth = order.clone();
        by_depth.sort_by_key(|&id| (depth[id], id));
        let emit = |order: &[usize]| -> Result<Tape, String> {
            let mut last_use = vec![usize::MAX; nodes.len()];
            for (i, &id) in order.iter().enumerate() {
                for o in reads(id).into_iter().flatten() {
                    last_use[o as usize] = i;
                }
            }

            let mut reg_of = vec![Reg::MAX; nodes.len()];
            if !root_is_var {
                for (id, n) in nodes.iter().enumerate() {
                    if let Node::Var(i) = n {
                        reg_of[id] = Reg::from(*i);
                    }
                }
            }
            let mut free: Vec<Reg> = Vec::new();
            let mut n_regs: usize = FIRST_REG;
            let mut insts = Vec::with_capacity(order.len());
            for (i, &id) in order.iter().enumerate() {
                let r = |o: Id| reg_of[o as usize];
                let op = match (fused(id), nodes[id]) {
                    (Some(Fused::AddSq(a, b)), _) => Op::AddSq(r(a), r(b)),
                    (Some(Fused::SubSq(a, b)), _) => Op::SubSq(r(a), r(b)),
                    (Some(Fused::CSubSq(c, b)), _) => Op::CSubSq(c, r(b)),
                    (Some(Fused::SqAddC(b, c)), _) => Op::SqAddC(r(b), c),
                    (None, n) => match n {
                        Node::Const(bits) => Op::Const(f64::from_bits(bits)),
                        Node::Un(u, a) => {
                            let a = r(a);
                            match u {
                                Un::Neg => Op::Neg(a),
                                Un::Sqrt => Op::Sqrt(a),
                                Un::Exp => Op::Exp(a),
                                Un::Ln => Op::Ln(a),
                                Un::Log10 => Op::Log10(a),
                                Un::Sin => Op::Sin(a),
                                Un::Cos => Op::Cos(a),
                                Un::Tan => Op::Tan(a),
                                Un::Asin => Op::Asin(a),
                                Un::Acos => Op::Acos(a),
                                Un::Atan => Op::Atan(a),
                                Un::Sinh => Op::Sinh(a),
                                Un::Cosh => Op::Cosh(a),
                                Un::Tanh => Op::Tanh(a),
                                Un::Abs => Op::Abs(a),
                                Un::Square => Op::Square(a),
                                Un::Recip => Op::Recip(a),
                                Un::PowI(n) => Op::PowI(a, n),
                                Un::PowC(c) => Op::PowC(a, f64::from_bits(c)),
                            }
                        }
                        Node::Bin(b, x, y) => match (b, constant(x), constant(y)) {
                            (Bin::Add, Some(c), None) => Op::AddC(r(y), c),
                            (Bin::Add, None, Some(c)) => Op::AddC(r(x), c),
                            (Bin::Sub, Some(c), None) => Op::RSubC(c, r(y)),
                            // a - c = a + (-c) exactly
                            (Bin::Sub, None, Some(c)) => Op::AddC(r(x), -c),
                            (Bin::Mul, Some(c), None) => Op::MulC(r(y), c),
                            (Bin::Mul, None, Some(c)) => Op::MulC(r(x), c),
                            (Bin::Div, Some(c), None) => Op::RDivC(c, r(y)),
                            (Bin::Div, None, Some(c)) => Op::DivC(r(x), c),
                            (Bin::Add, ..) => Op::Add(r(x), r(y)),
                            (Bin::Sub, ..) => Op::Sub(r(x), r(y)),
                            (Bin::Mul, ..) => Op::Mul(r(x), r(y)),
                            (Bin::Div, ..) => Op::Div(r(x), r(y)),
                            (Bin::Pow, ..) => Op::Pow(r(x), r(y)),
                            (Bin::Atan2, ..) => Op::Atan2(r(x), r(y)),
                            (Bin::Min, ..) => Op::Min(r(x), r(y)),
                            (Bin::Max, ..) => Op::Max(r(x), r(y)),
                            (Bin::Hypot, ..) => Op::Hypot(r(x), r(y)),
                        },
                        Node::Var(i) => Op::Var(i),
                    },
                };
                // operands read for the last time free their registers
                let mut operands = reads(id);
                if operands[0] == operands[1] {
                    operands[1] = None;
                }
                for o in operands.iter().flatten() {
                    let reg = reg_of[*o as usize];
                    if last_use[*o as usize] == i
                        && reg != Reg::MAX
                        && usize::from(reg) >= FIRST_REG
                    {
                        free.push(reg);
                    }
                }
                let dst = match free.pop() {
                    Some(reg) => reg,
                    None => {
                        let reg = Reg::try_from(n_regs)
                            .ok()
                            .filter(|&reg| reg != Reg::MAX)
                            .ok_or_else(|| "expression too large to compile".to_string())?;
                        n_regs += 1;
                        reg
                    }
                };
                reg_of[id] = dst;
                insts.push(Inst { dst, op });
            }
            Ok(Tape {
                insts: insts.into_boxed_slice(),
                n_regs,
                out: Output::Reg(reg_of[root as usize]),
            })
        };
        match emit(&by_depth)? {
            t if t.n_regs <= 32 => Ok(t),
            _ => emit(&order),
        }
    }
}
