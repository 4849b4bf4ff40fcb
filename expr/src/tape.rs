//! The compiled tape: a straight-line register program run over any [`Scalar`].
//!
//! Each [`Inst`] reads its operands and then writes register `dst`, so `dst`
//! may reuse an operand's register. Operands 0, 1, 2 are the variables x, y,
//! z: they are built from the point where they are read, never stored. (Stored
//! in the register file before the loop, their constant gradient lanes were
//! merged by the compiler into stores that straddled the 16-byte lane pairs
//! the tape loads, and every such load missed store-to-load forwarding;
//! loading them with instructions cost three dispatches.) Constants
//! are immediates inside the instructions (`AddC`, `MulC`, …), so a constant
//! never costs a dual-number register. Evaluation uses a stack array sized to
//! the tape's register count and allocates nothing. Only a tape with more
//! than [`MAX_STACK_REGS`] values live at once (say a product of 80 distinct
//! subexpressions that are each used again later) falls back to one heap
//! buffer per call; no medium formula comes near that.

use crate::dual::Scalar;

/// Register index.
pub(crate) type Reg = u16;

/// Operands below this are the variables x, y, z; registers start here.
pub(crate) const FIRST_REG: usize = 3;

/// The largest register file kept on the stack.
pub(crate) const MAX_STACK_REGS: usize = 64;

/// One tape operation; `Reg` fields are operand registers, `f64` fields immediates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Op {
    /// Load variable 0 (x), 1 (y) or 2 (z): only when the expression is one variable.
    Var(u8),
    /// Load a constant (only for constant operands of two-argument functions).
    Const(f64),
    Add(Reg, Reg),
    Sub(Reg, Reg),
    Mul(Reg, Reg),
    Div(Reg, Reg),
    /// `a + c`.
    AddC(Reg, f64),
    /// `c - a`.
    RSubC(f64, Reg),
    /// `a * c`.
    MulC(Reg, f64),
    /// `a / c`.
    DivC(Reg, f64),
    /// `c / a`.
    RDivC(f64, Reg),
    /// `a + b²`.
    AddSq(Reg, Reg),
    /// `a - b²`.
    SubSq(Reg, Reg),
    /// `c - b²`.
    CSubSq(f64, Reg),
    /// `b² + c`.
    SqAddC(Reg, f64),
    Neg(Reg),
    Square(Reg),
    Recip(Reg),
    PowI(Reg, i32),
    PowC(Reg, f64),
    Pow(Reg, Reg),
    Sqrt(Reg),
    Exp(Reg),
    Ln(Reg),
    Log10(Reg),
    Sin(Reg),
    Cos(Reg),
    Tan(Reg),
    Asin(Reg),
    Acos(Reg),
    Atan(Reg),
    Sinh(Reg),
    Cosh(Reg),
    Tanh(Reg),
    Abs(Reg),
    Atan2(Reg, Reg),
    Min(Reg, Reg),
    Max(Reg, Reg),
    Hypot(Reg, Reg),
}

/// One instruction: compute `op`, store it in register `dst`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Inst {
    pub dst: Reg,
    pub op: Op,
}

/// Where the result lives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Output {
    /// The expression folded to a constant.
    Const(f64),
    /// The result is in this register after the run.
    Reg(Reg),
}

/// A compiled program.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Tape {
    pub insts: Box<[Inst]>,
    /// Registers used.
    pub n_regs: usize,
    pub out: Output,
}

impl Tape {
    /// Run the tape with x, y, z set to `var(0)`, `var(1)`, `var(2)`.
    #[inline]
    pub fn run<T: Scalar>(&self, var: impl Fn(usize) -> T) -> T {
        let r = match self.out {
            Output::Const(c) => return T::constant(c),
            Output::Reg(r) => r as usize,
        };
        // pick the smallest stack register file that fits
        match self.n_regs {
            0..=4 => self.run_on_stack::<T, 4>(var, r),
            5..=8 => self.run_on_stack::<T, 8>(var, r),
            9..=32 => self.run_on_stack::<T, 32>(var, r),
            33..=MAX_STACK_REGS => self.run_on_stack::<T, MAX_STACK_REGS>(var, r),
            n => {
                let mut regs = vec![T::constant(0.0); n];
                self.exec(&mut regs, var, r)
            }
        }
    }

    #[inline(always)]
    fn run_on_stack<T: Scalar, const N: usize>(&self, var: impl Fn(usize) -> T, out: usize) -> T {
        let mut regs = [T::constant(0.0); N];
        self.exec(&mut regs, var, out)
    }

    #[inline(always)]
    fn exec<T: Scalar>(&self, regs: &mut [T], var: impl Fn(usize) -> T, out: usize) -> T {
        for inst in self.insts.iter() {
            let ld = |a: Reg| {
                let a = usize::from(a);
                if a < FIRST_REG { var(a) } else { regs[a] }
            };
            let v = match inst.op {
                Op::Var(i) => var(usize::from(i)),
                Op::Const(c) => T::constant(c),
                Op::Add(a, b) => ld(a) + ld(b),
                Op::Sub(a, b) => ld(a) - ld(b),
                Op::Mul(a, b) => ld(a) * ld(b),
                Op::Div(a, b) => ld(a) / ld(b),
                Op::AddC(a, c) => ld(a) + c,
                Op::RSubC(c, a) => ld(a).rsub(c),
                Op::MulC(a, c) => ld(a) * c,
                Op::DivC(a, c) => ld(a) / c,
                Op::RDivC(c, a) => ld(a).rdiv(c),
                Op::AddSq(a, b) => ld(a) + ld(b).square(),
                Op::SubSq(a, b) => ld(a) - ld(b).square(),
                Op::CSubSq(c, b) => ld(b).square().rsub(c),
                Op::SqAddC(b, c) => ld(b).square() + c,
                Op::Neg(a) => -ld(a),
                Op::Square(a) => ld(a).square(),
                Op::Recip(a) => ld(a).recip(),
                Op::PowI(a, n) => ld(a).powi(n),
                Op::PowC(a, c) => ld(a).powf(c),
                Op::Pow(a, b) => ld(a).pow(ld(b)),
                Op::Sqrt(a) => ld(a).sqrt(),
                Op::Exp(a) => ld(a).exp(),
                Op::Ln(a) => ld(a).ln(),
                Op::Log10(a) => ld(a).log10(),
                Op::Sin(a) => ld(a).sin(),
                Op::Cos(a) => ld(a).cos(),
                Op::Tan(a) => ld(a).tan(),
                Op::Asin(a) => ld(a).asin(),
                Op::Acos(a) => ld(a).acos(),
                Op::Atan(a) => ld(a).atan(),
                Op::Sinh(a) => ld(a).sinh(),
                Op::Cosh(a) => ld(a).cosh(),
                Op::Tanh(a) => ld(a).tanh(),
                Op::Abs(a) => ld(a).abs(),
                Op::Atan2(a, b) => ld(a).atan2(ld(b)),
                Op::Min(a, b) => ld(a).min(ld(b)),
                Op::Max(a, b) => ld(a).max(ld(b)),
                Op::Hypot(a, b) => ld(a).hypot(ld(b)),
            };
            regs[inst.dst as usize] = v;
        }
        regs[out]
    }
}
