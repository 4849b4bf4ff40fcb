//! The compiled tape: a straight-line register program run over any [`Scalar`].
//!
//! Each [`Inst`] reads its operand registers and then writes `dst`, so `dst`
//! may reuse an operand's register. The variables are loaded by `Var`
//! instructions, inside the loop, through the same store as every other
//! result: written before the loop, the compiler merged their constant
//! gradient lanes into stores that straddled the 16-byte lane pairs the tape
//! loads, and every such load missed store-to-load forwarding. Constants
//! are immediates inside the instructions (`AddC`, `MulC`, …), so a constant
//! never costs a dual-number register. Evaluation uses a stack array sized to
//! the tape's register count and allocates nothing (tapes needing more than
//! [`MAX_STACK_REGS`] registers, which takes thousands of nodes, fall back to
//! one heap buffer per call).

use crate::dual::Scalar;

/// Register index.
pub(crate) type Reg = u16;

/// The largest register file kept on the stack.
pub(crate) const MAX_STACK_REGS: usize = 64;

/// One tape operation; `Reg` fields are operand registers, `f64` fields immediates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Op {
    /// Load variable 0 (x), 1 (y) or 2 (z).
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
            let v = match inst.op {
                Op::Var(i) => var(usize::from(i)),
                Op::Const(c) => T::constant(c),
                Op::Add(a, b) => regs[a as usize] + regs[b as usize],
                Op::Sub(a, b) => regs[a as usize] - regs[b as usize],
                Op::Mul(a, b) => regs[a as usize] * regs[b as usize],
                Op::Div(a, b) => regs[a as usize] / regs[b as usize],
                Op::AddC(a, c) => regs[a as usize] + c,
                Op::RSubC(c, a) => regs[a as usize].rsub(c),
                Op::MulC(a, c) => regs[a as usize] * c,
                Op::DivC(a, c) => regs[a as usize] / c,
                Op::RDivC(c, a) => regs[a as usize].rdiv(c),
                Op::Neg(a) => -regs[a as usize],
                Op::Square(a) => regs[a as usize].square(),
                Op::Recip(a) => regs[a as usize].recip(),
                Op::PowI(a, n) => regs[a as usize].powi(n),
                Op::PowC(a, c) => regs[a as usize].powf(c),
                Op::Pow(a, b) => regs[a as usize].pow(regs[b as usize]),
                Op::Sqrt(a) => regs[a as usize].sqrt(),
                Op::Exp(a) => regs[a as usize].exp(),
                Op::Ln(a) => regs[a as usize].ln(),
                Op::Log10(a) => regs[a as usize].log10(),
                Op::Sin(a) => regs[a as usize].sin(),
                Op::Cos(a) => regs[a as usize].cos(),
                Op::Tan(a) => regs[a as usize].tan(),
                Op::Asin(a) => regs[a as usize].asin(),
                Op::Acos(a) => regs[a as usize].acos(),
                Op::Atan(a) => regs[a as usize].atan(),
                Op::Sinh(a) => regs[a as usize].sinh(),
                Op::Cosh(a) => regs[a as usize].cosh(),
                Op::Tanh(a) => regs[a as usize].tanh(),
                Op::Abs(a) => regs[a as usize].abs(),
                Op::Atan2(a, b) => regs[a as usize].atan2(regs[b as usize]),
                Op::Min(a, b) => regs[a as usize].min(regs[b as usize]),
                Op::Max(a, b) => regs[a as usize].max(regs[b as usize]),
                Op::Hypot(a, b) => regs[a as usize].hypot(regs[b as usize]),
            };
            regs[inst.dst as usize] = v;
        }
        regs[out]
    }
}
