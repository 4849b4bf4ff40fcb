//! The lexer and the recursive-descent parser.
//!
//! Grammar, loosest binding first (`^` is right-associative and binds tighter
//! than unary minus, so `-x^2 = -(x^2)` and `2^-x = 2^(-x)`):
//! ```text
//! expr    := term (('+' | '-') term)*
//! term    := unary (('*' | '/') unary)*
//! unary   := ('-' | '+') unary | power
//! power   := primary ('^' unary)?
//! primary := NUMBER | NAME | NAME '(' expr (',' expr)* ')' | '(' expr ')'
//! ```
//! The parser drives a [`Builder`] directly; there is no syntax tree.

use crate::ExprError;
use crate::compile::{Bin, Builder, Id, Un};

/// The deepest nesting of parentheses, unary signs and exponents accepted.
const MAX_DEPTH: usize = 200;

/// Every name the language knows, for error messages.
pub(crate) const KNOWN: &str = "x, y, z, r, pi, e, sqrt, exp, ln, log, log10, sin, cos, tan, \
     asin, acos, atan, atan2, sinh, cosh, tanh, abs, min, max, pow, hypot";

#[derive(Debug, Clone, PartialEq)]
enum Tok {
    Num(f64),
    Name(String),
    Plus,
    Minus,
    Star,
    Slash,
    Caret,
    LParen,
    RParen,
    Comma,
    End,
}

#[derive(Debug, Clone)]
struct Token {
    tok: Tok,
    /// 1-based character column of the first character.
    col: usize,
    /// The source text of the token.
    text: String,
}

fn err(column: usize, message: impl Into<String>) -> ExprError {
    ExprError {
        column,
        message: message.into(),
    }
}

fn lex(src: &str) -> Result<Vec<Token>, ExprError> {
    let chars: Vec<char> = src.chars().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        let col = i + 1;
        if c.is_whitespace() {
            i += 1;
            continue;
        }
        let start = i;
        let tok = if c.is_ascii_digit() || c == '.' {
            // digits and dots, then an optional exponent e[+-]digits
            while i < chars.len() && (chars[i].is_ascii_digit() || chars[i] == '.') {
                i += 1;
            }
            if i < chars.len() && matches!(chars[i], 'e' | 'E') {
                let mut j = i + 1;
                if j < chars.len() && matches!(chars[j], '+' | '-') {
                    j += 1;
                }
                if j < chars.len() && chars[j].is_ascii_digit() {
                    while j < chars.len() && chars[j].is_ascii_digit() {
                        j += 1;
                    }
                    i = j;
                } else if !(j < chars.len() && chars[j].is_alphanumeric()) || j > i + 1 {
                    // `2e`, `2e+`: an exponent without digits
                    let text: String = chars[start..j].iter().collect();
                    return Err(err(col, format!("invalid number `{text}`")));
                }
            }
            let text: String = chars[start..i].iter().collect();
            match text.parse::<f64>() {
                Ok(v) => Tok::Num(v),
                Err(_) => return Err(err(col, format!("invalid number `{text}`"))),
            }
        } else if c.is_alphabetic() || c == '_' {
            while i < chars.len() && (chars[i].is_alphanumeric() || chars[i] == '_') {
                i += 1;
            }
            Tok::Name(chars[start..i].iter().collect())
        } else {
            i += 1;
            match c {
                '+' => Tok::Plus,
                '-' => Tok::Minus,
                '*' => Tok::Star,
                '/' => Tok::Slash,
                '^' => Tok::Caret,
                '(' => Tok::LParen,
                ')' => Tok::RParen,
                ',' => Tok::Comma,
                _ => return Err(err(col, format!("unexpected character `{c}`"))),
            }
        };
        out.push(Token {
            tok,
            col,
            text: chars[start..i].iter().collect(),
        });
    }
    out.push(Token {
        tok: Tok::End,
        col: chars.len() + 1,
        text: String::new(),
    });
    Ok(out)
}

/// How a name is used.
enum Name {
    Value(fn(&mut Builder) -> Id),
    Fn1(Un),
    Fn2(Bin),
    Pow,
}

fn lookup(name: &str) -> Option<Name> {
    Some(match name {
        "x" => Name::Value(|b| b.var(0)),
        "y" => Name::Value(|b| b.var(1)),
        "z" => Name::Value(|b| b.var(2)),
        "r" => Name::Value(Builder::r),
        "pi" => Name::Value(|b| b.constant(std::f64::consts::PI)),
        "e" => Name::Value(|b| b.constant(std::f64::consts::E)),
        "sqrt" => Name::Fn1(Un::Sqrt),
        "exp" => Name::Fn1(Un::Exp),
        "ln" | "log" => Name::Fn1(Un::Ln),
        "log10" => Name::Fn1(Un::Log10),
        "sin" => Name::Fn1(Un::Sin),
        "cos" => Name::Fn1(Un::Cos),
        "tan" => Name::Fn1(Un::Tan),
        "asin" => Name::Fn1(Un::Asin),
        "acos" => Name::Fn1(Un::Acos),
        "atan" => Name::Fn1(Un::Atan),
        "sinh" => Name::Fn1(Un::Sinh),
        "cosh" => Name::Fn1(Un::Cosh),
        "tanh" => Name::Fn1(Un::Tanh),
        "abs" => Name::Fn1(Un::Abs),
        "atan2" => Name::Fn2(Bin::Atan2),
        "min" => Name::Fn2(Bin::Min),
        "max" => Name::Fn2(Bin::Max),
        "hypot" => Name::Fn2(Bin::Hypot),
        "pow" => Name::Pow,
        _ => return None,
    })
}

fn describe(t: &Token) -> String {
    match t.tok {
        Tok::End => "end of input".to_string(),
        _ => format!("`{}`", t.text),
    }
}

struct Parser {
    toks: Vec<Token>,
    pos: usize,
    depth: usize,
    b: Builder,
}

impl Parser {
    fn peek(&self) -> &Token {
        &self.toks[self.pos]
    }

    fn next(&mut self) -> Token {
        let t = self.toks[self.pos].clone();
        if t.tok != Tok::End {
            self.pos += 1;
        }
        t
    }

    fn enter(&mut self, col: usize) -> Result<(), ExprError> {
        self.depth += 1;
        if self.depth > MAX_DEPTH {
            return Err(err(
                col,
                format!("expression nested too deeply (limit {MAX_DEPTH})"),
            ));
        }
        Ok(())
    }

    fn expr(&mut self) -> Result<Id, ExprError> {
        let mut lhs = self.term()?;
        loop {
            let op = match self.peek().tok {
                Tok::Plus => Bin::Add,
                Tok::Minus => Bin::Sub,
                _ => return Ok(lhs),
            };
            self.next();
            let rhs = self.term()?;
            lhs = self.b.binary(op, lhs, rhs);
        }
    }

    fn term(&mut self) -> Result<Id, ExprError> {
        let mut lhs = self.unary()?;
        loop {
            let op = match self.peek().tok {
                Tok::Star => Bin::Mul,
                Tok::Slash => Bin::Div,
                _ => return Ok(lhs),
            };
            self.next();
            let rhs = self.unary()?;
            lhs = self.b.binary(op, lhs, rhs);
        }
    }

    fn unary(&mut self) -> Result<Id, ExprError> {
        let t = self.peek().clone();
        match t.tok {
            Tok::Minus | Tok::Plus => {
                self.next();
                self.enter(t.col)?;
                let a = self.unary()?;
                self.depth -= 1;
                Ok(if t.tok == Tok::Minus {
                    self.b.unary(Un::Neg, a)
                } else {
                    a
                })
            }
            _ => self.power(),
        }
    }

    fn power(&mut self) -> Result<Id, ExprError> {
        let base = self.primary()?;
        if self.peek().tok != Tok::Caret {
            return Ok(base);
        }
        let caret = self.next();
        self.enter(caret.col)?;
        // right-associative, and the exponent may carry a sign: 2^-x^2 = 2^(-(x^2))
        let exponent = self.unary()?;
        self.depth -= 1;
        Ok(self.b.pow(base, exponent))
    }

    fn primary(&mut self) -> Result<Id, ExprError> {
        let t = self.next();
        match &t.tok {
            Tok::Num(v) => Ok(self.b.constant(*v)),
            Tok::LParen => {
                self.enter(t.col)?;
                let inner = self.expr()?;
                self.close(&t)?;
                self.depth -= 1;
                Ok(inner)
            }
            Tok::Name(name) => self.name(&t, name),
            // `x**2`: two adjacent stars
            Tok::Star
                if self.pos >= 2
                    && self.toks[self.pos - 2].tok == Tok::Star
                    && self.toks[self.pos - 2].col + 1 == t.col =>
            {
                Err(err(t.col, "unexpected `*`: write powers as x^2, not x**2"))
            }
            Tok::RParen if self.pos >= 2 && self.toks[self.pos - 2].tok == Tok::LParen => {
                Err(err(t.col, "empty parentheses"))
            }
            _ => Err(err(
                t.col,
                format!("expected a number, name or `(`, found {}", describe(&t)),
            )),
        }
    }

    /// Expect the `)` matching `open`.
    fn close(&mut self, open: &Token) -> Result<(), ExprError> {
        let t = self.peek().clone();
        match t.tok {
            Tok::RParen => {
                self.next();
                Ok(())
            }
            Tok::End => Err(err(open.col, "unclosed parenthesis")),
            _ => Err(err(
                t.col,
                format!("expected `)` or an operator, found {}", describe(&t)),
            )),
        }
    }

    fn name(&mut self, t: &Token, name: &str) -> Result<Id, ExprError> {
        let Some(kind) = lookup(name) else {
            return Err(err(
                t.col,
                format!("unknown name `{name}` (known: {KNOWN})"),
            ));
        };
        let called = self.peek().tok == Tok::LParen;
        let arity = match kind {
            Name::Value(make) => {
                if called {
                    return Err(err(
                        self.peek().col,
                        format!("`{name}` is not a function; missing operator before `(`?"),
                    ));
                }
                return Ok(make(&mut self.b));
            }
            Name::Fn1(_) => 1,
            Name::Fn2(_) | Name::Pow => 2,
        };
        if !called {
            return Err(err(
                t.col,
                format!("`{name}` is a function: write {name}(...)"),
            ));
        }
        let open = self.next();
        self.enter(open.col)?;
        let mut args = vec![self.expr()?];
        while self.peek().tok == Tok::Comma {
            self.next();
            args.push(self.expr()?);
        }
        self.close(&open)?;
        self.depth -= 1;
        if args.len() != arity {
            let plural = if arity == 1 { "" } else { "s" };
            return Err(err(
                t.col,
                format!(
                    "`{name}` takes {arity} argument{plural}, found {}",
                    args.len()
                ),
            ));
        }
        Ok(match kind {
            Name::Fn1(op) => self.b.unary(op, args[0]),
            Name::Fn2(op) => self.b.binary(op, args[0], args[1]),
            Name::Pow => self.b.pow(args[0], args[1]),
            Name::Value(_) => unreachable!("values returned above"),
        })
    }
}

/// Parse `src` into a builder and the root node.
pub(crate) fn parse(src: &str) -> Result<(Builder, Id), ExprError> {
    let toks = lex(src)?;
    let mut p = Parser {
        toks,
        pos: 0,
        depth: 0,
        b: Builder::default(),
    };
    if p.peek().tok == Tok::End {
        return Err(err(1, "empty expression"));
    }
    let root = p.expr()?;
    let t = p.peek().clone();
    match t.tok {
        Tok::End => Ok((p.b, root)),
        Tok::RParen => Err(err(t.col, "unmatched `)`")),
        _ => Err(err(
            t.col,
            format!(
                "unexpected {} after a complete expression; missing operator?",
                describe(&t)
            ),
        )),
    }
}
