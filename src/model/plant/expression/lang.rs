//! The expression language of equation plants: a parser with the byte offset
//! of every token, a tape compiled once (parameters folded into constants),
//! and one evaluator over `f64` and over dual numbers (exact derivatives).
//!
//! Grammar, loosest first: `a + b`, `a - b`; `a * b`, `a / b`; `-a`, `+a`;
//! `a ^ b` (right-associative, binding tighter than a sign: `-x^2 = -(x^2)`,
//! `2^-1 = 0.5`); numbers (`2`, `0.5`, `1e-3`), names, calls `f(a, b)` and
//! parentheses.
//!
//! Written here rather than taken from a crate: the crates compared
//! (`benches/expression.rs`: exmex, fasteval) either have no functions of two
//! arguments in call syntax (`atan2(y, x)`, `min`, `max`, `pow`,
//! `sat(z, eps)`: exmex has only unary functions and binary operators) or are
//! no longer maintained (fasteval, last release 2020); neither reports the
//! position of a bad token, which a scenario error must name. Evaluation is a
//! flat tape on an accumulator and a fixed stack, and the same tape evaluated
//! on dual numbers gives the linearisation's exact derivatives. Measured in
//! the closed loop: the paper's case 1 written as an equation takes 1.10× the
//! CPU time of the built-in plant (BENCHMARKS.md, section 12); and alone
//! (`benches/expression.rs`, the pendulum's acceleration at 1000 states,
//! criterion medians on a quiet machine) 41 ns per evaluation against exmex's
//! 70 ns and fasteval's 101 ns (the same formula compiled as Rust: 16 ns).

use std::fmt;

/// A function of the language.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Func {
    /// `sin(x)`.
    Sin,
    /// `cos(x)`.
    Cos,
    /// `tan(x)`.
    Tan,
    /// `asin(x)`.
    Asin,
    /// `acos(x)`.
    Acos,
    /// `atan(x)`.
    Atan,
    /// `atan2(y, x)`: the angle of `(x, y)`.
    Atan2,
    /// `sinh(x)`.
    Sinh,
    /// `cosh(x)`.
    Cosh,
    /// `tanh(x)`.
    Tanh,
    /// `exp(x)`.
    Exp,
    /// `ln(x)`, the natural logarithm.
    Ln,
    /// `log10(x)`.
    Log10,
    /// `sqrt(x)`.
    Sqrt,
    /// `abs(x)`.
    Abs,
    /// `sign(x)`: `-1`, `0` or `1` (zero at zero).
    Sign,
    /// `min(a, b)`.
    Min,
    /// `max(a, b)`.
    Max,
    /// `pow(a, b) = a^b`.
    Pow,
    /// `sat(z, eps) = clamp(z / eps, -1, 1)`, the boundary-layer saturation.
    Sat,
}

impl Func {
    /// Every function, for messages and the documentation.
    pub const ALL: [Func; 20] = [
        Func::Sin,
        Func::Cos,
        Func::Tan,
        Func::Asin,
        Func::Acos,
        Func::Atan,
        Func::Atan2,
        Func::Sinh,
        Func::Cosh,
        Func::Tanh,
        Func::Exp,
        Func::Ln,
        Func::Log10,
        Func::Sqrt,
        Func::Abs,
        Func::Sign,
        Func::Min,
        Func::Max,
        Func::Pow,
        Func::Sat,
    ];

    /// Its name in an expression.
    pub fn name(self) -> &'static str {
        match self {
            Func::Sin => "sin",
            Func::Cos => "cos",
            Func::Tan => "tan",
            Func::Asin => "asin",
            Func::Acos => "acos",
            Func::Atan => "atan",
            Func::Atan2 => "atan2",
            Func::Sinh => "sinh",
            Func::Cosh => "cosh",
            Func::Tanh => "tanh",
            Func::Exp => "exp",
            Func::Ln => "ln",
            Func::Log10 => "log10",
            Func::Sqrt => "sqrt",
            Func::Abs => "abs",
            Func::Sign => "sign",
            Func::Min => "min",
            Func::Max => "max",
            Func::Pow => "pow",
            Func::Sat => "sat",
        }
    }

    /// Its number of arguments.
    pub fn arity(self) -> usize {
        match self {
            Func::Atan2 | Func::Min | Func::Max | Func::Pow | Func::Sat => 2,
            _ => 1,
        }
    }

    fn from_name(name: &str) -> Option<Func> {
        Func::ALL.into_iter().find(|f| f.name() == name)
    }
}

/// Why an expression was refused: the byte offset of the bad token in the
/// expression and what is wrong.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{message}")]
pub struct ParseError {
    /// Byte offset of the bad token in the expression.
    pub offset: usize,
    /// What is wrong.
    pub message: String,
}

/// A binary operator.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum BinOp {
    Add,
    Sub,
    Mul,
    Div,
    Pow,
}

/// A parsed expression.
#[derive(Clone, Debug, PartialEq)]
enum Node {
    Num(f64),
    Var(Slot),
    Neg(Box<Node>),
    Bin(BinOp, Box<Node>, Box<Node>),
    Call(Func, Vec<Node>),
}

/// A variable of an expression: where [`Compiled::eval`] reads it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Slot {
    /// Entry `i` of the state `x = [q, q̇, z]`.
    State(u16),
    /// Input `u_{i+1}`.
    Input(u16),
    /// Disturbance `d_{i+1}`.
    Disturbance(u16),
    /// The time `t`.
    Time,
}

/// What a name in an expression stands for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Name {
    /// A variable.
    Slot(Slot),
    /// A constant (a parameter).
    Constant(f64),
}

#[derive(Clone, Debug, PartialEq)]
enum Token {
    Num(f64),
    Ident(String),
    Op(char),
    Open,
    Close,
    Comma,
    End,
}

fn lex(text: &str) -> Result<Vec<(Token, usize)>, ParseError> {
    let bytes = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        let c = bytes[i];
        let start = i;
        if c.is_ascii_whitespace() {
            i += 1;
            continue;
        }
        let token = if c.is_ascii_digit() || c == b'.' {
            i = number_end(bytes, i);
            let s = &text[start..i];
            match s.parse::<f64>() {
                Ok(v) if v.is_finite() => Token::Num(v),
                _ => return Err(err(start, format!("`{s}` is not a number"))),
            }
        } else if c.is_ascii_alphabetic() || c == b'_' {
            while i < bytes.len() && (bytes[i].is_ascii_alphanumeric() || bytes[i] == b'_') {
                i += 1;
            }
            Token::Ident(text[start..i].to_string())
        } else {
            i += 1;
            match c {
                b'+' | b'-' | b'*' | b'/' | b'^' => Token::Op(c as char),
                b'(' => Token::Open,
                b')' => Token::Close,
                b',' => Token::Comma,
                _ => {
                    let ch = text[start..].chars().next().unwrap_or('?');
                    return Err(err(start, format!("unexpected character `{ch}`")));
                }
            }
        };
        out.push((token, start));
    }
    out.push((Token::End, text.len()));
    Ok(out)
}

/// The end of the number starting at `i`: digits, a point, an exponent.
fn number_end(b: &[u8], mut i: usize) -> usize {
    while i < b.len() && (b[i].is_ascii_digit() || b[i] == b'.') {
        i += 1;
    }
    if i < b.len() && (b[i] == b'e' || b[i] == b'E') {
        let mut j = i + 1;
        if j < b.len() && (b[j] == b'+' || b[j] == b'-') {
            j += 1;
        }
        if j < b.len() && b[j].is_ascii_digit() {
            i = j;
            while i < b.len() && b[i].is_ascii_digit() {
                i += 1;
            }
        }
    }
    i
}

fn err(offset: usize, message: impl Into<String>) -> ParseError {
    ParseError {
        offset,
        message: message.into(),
    }
}

/// The names an expression may use, for resolving and for messages.
pub struct Names<'a> {
    /// Name → meaning.
    pub resolve: &'a dyn Fn(&str) -> Option<Name>,
    /// The names in words, for an unknown name's message
    /// (`q1, dq1, u1, d1, t, g_l`).
    pub listed: &'a str,
}

struct Parser<'a> {
    tokens: Vec<(Token, usize)>,
    pos: usize,
    names: &'a Names<'a>,
}

impl Parser<'_> {
    fn peek(&self) -> &Token {
        &self.tokens[self.pos.min(self.tokens.len() - 1)].0
    }

    fn offset(&self) -> usize {
        self.tokens[self.pos.min(self.tokens.len() - 1)].1
    }

    fn next(&mut self) -> (Token, usize) {
        let t = self.tokens[self.pos.min(self.tokens.len() - 1)].clone();
        self.pos += 1;
        t
    }

    fn expr(&mut self, depth: usize) -> Result<Node, ParseError> {
        if depth > MAX_NESTING {
            return Err(err(
                self.offset(),
                format!("nested more than {MAX_NESTING} levels deep"),
            ));
        }
        let mut lhs = self.term(depth)?;
        while let Token::Op(c @ ('+' | '-')) = *self.peek() {
            self.next();
            let rhs = self.term(depth)?;
            let op = if c == '+' { BinOp::Add } else { BinOp::Sub };
            lhs = Node::Bin(op, Box::new(lhs), Box::new(rhs));
        }
        Ok(lhs)
    }

    fn term(&mut self, depth: usize) -> Result<Node, ParseError> {
        let mut lhs = self.unary(depth)?;
        while let Token::Op(c @ ('*' | '/')) = *self.peek() {
            self.next();
            let rhs = self.unary(depth)?;
            let op = if c == '*' { BinOp::Mul } else { BinOp::Div };
            lhs = Node::Bin(op, Box::new(lhs), Box::new(rhs));
        }
        Ok(lhs)
    }

    fn unary(&mut self, depth: usize) -> Result<Node, ParseError> {
        match *self.peek() {
            Token::Op('-') => {
                self.next();
                Ok(Node::Neg(Box::new(self.unary(depth + 1)?)))
            }
            Token::Op('+') => {
                self.next();
                self.unary(depth + 1)
            }
            _ => self.power(depth),
        }
    }

    fn power(&mut self, depth: usize) -> Result<Node, ParseError> {
        let base = self.atom(depth)?;
        if let Token::Op('^') = self.peek() {
            self.next();
            let exponent = self.unary(depth + 1)?;
            return Ok(Node::Bin(BinOp::Pow, Box::new(base), Box::new(exponent)));
        }
        Ok(base)
    }

    fn atom(&mut self, depth: usize) -> Result<Node, ParseError> {
        let (token, at) = self.next();
        match token {
            Token::Num(v) => Ok(Node::Num(v)),
            Token::Open => {
                let inner = self.expr(depth + 1)?;
                self.expect_close(at)?;
                Ok(inner)
            }
            Token::Ident(name) if *self.peek() == Token::Open => self.call(&name, at, depth),
            Token::Ident(name) => match (self.names.resolve)(&name) {
                Some(Name::Slot(i)) => Ok(Node::Var(i)),
                Some(Name::Constant(v)) => Ok(Node::Num(v)),
                None if Func::from_name(&name).is_some() => Err(err(
                    at,
                    format!("`{name}` is a function: call it as `{name}(…)`"),
                )),
                None => Err(err(
                    at,
                    format!(
                        "unknown variable `{name}`; the variables are: {}",
                        self.names.listed
                    ),
                )),
            },
            Token::End => Err(err(at, "unexpected end of the expression")),
            other => Err(err(at, format!("unexpected {}", describe(&other)))),
        }
    }

    fn expect_close(&mut self, open: usize) -> Result<(), ParseError> {
        match self.next() {
            (Token::Close, _) => Ok(()),
            (Token::End, at) => Err(err(
                at,
                format!("unclosed `(` (opened at character {})", open + 1),
            )),
            (other, at) => Err(err(
                at,
                format!("expected `)` or an operator, found {}", describe(&other)),
            )),
        }
    }

    fn call(&mut self, name: &str, at: usize, depth: usize) -> Result<Node, ParseError> {
        let Some(func) = Func::from_name(name) else {
            let list: Vec<&str> = Func::ALL.iter().map(|f| f.name()).collect();
            return Err(err(
                at,
                format!(
                    "unknown function `{name}`; the functions are: {}",
                    list.join(" ")
                ),
            ));
        };
        let open = self.offset();
        self.next();
        let mut args = Vec::new();
        if *self.peek() != Token::Close {
            loop {
                args.push(self.expr(depth + 1)?);
                if *self.peek() != Token::Comma {
                    break;
                }
                self.next();
            }
        }
        self.expect_close(open)?;
        if args.len() != func.arity() {
            return Err(err(
                at,
                format!(
                    "`{name}` takes {} argument(s), found {}",
                    func.arity(),
                    args.len()
                ),
            ));
        }
        Ok(Node::Call(func, args))
    }
}

fn describe(t: &Token) -> String {
    match t {
        Token::Num(v) => format!("number `{v}`"),
        Token::Ident(s) => format!("name `{s}`"),
        Token::Op(c) => format!("`{c}`"),
        Token::Open => "`(`".into(),
        Token::Close => "`)`".into(),
        Token::Comma => "`,`".into(),
        Token::End => "the end of the expression".into(),
    }
}

/// Deepest nesting of parentheses, calls and signs accepted.
pub const MAX_NESTING: usize = 24;

/// The evaluation stack's size, a power of two: a tape that needs more is
/// refused, so an index masked by `STACK - 1` is the index itself.
const STACK: usize = 32;
const _: () = assert!(STACK.is_power_of_two());

/// A leaf of an expression: a constant or a variable.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Operand {
    Const(f64),
    Var(Slot),
}

/// One instruction of a compiled expression: an accumulator machine whose
/// pending operands wait on a stack. An operation whose right operand is a
/// leaf reads it in place (`BinWith`, `Call2With`): most of an equation's
/// instructions touch only the accumulator.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Op {
    /// Push the accumulator; it becomes the operand.
    Load(Operand),
    /// `acc = -acc`.
    Neg,
    /// `acc = pop() op acc`.
    Bin(BinOp),
    /// `acc = acc op operand`.
    BinWith(BinOp, Operand),
    /// `acc = f(acc)`.
    Call1(Func),
    /// `acc = f(pop(), acc)`.
    Call2(Func),
    /// `acc = f(acc, operand)`.
    Call2With(Func, Operand),
}

/// An expression compiled once: parameters folded into constants, constant
/// subexpressions evaluated, then a flat tape run on an accumulator and a
/// fixed stack.
#[derive(Clone, Debug, PartialEq)]
pub struct Compiled {
    tape: Vec<Op>,
}

impl Compiled {
    /// Parses and compiles `text`, its names resolved by `names`.
    pub fn new(text: &str, names: &Names) -> Result<Compiled, ParseError> {
        let mut p = Parser {
            tokens: lex(text)?,
            pos: 0,
            names,
        };
        let node = p.expr(0)?;
        if *p.peek() != Token::End {
            let found = describe(p.peek());
            return Err(err(
                p.offset(),
                format!("expected an operator, found {found}"),
            ));
        }
        let node = fold(node);
        let mut tape = Vec::new();
        emit(&node, &mut tape);
        if stack_depth(&tape) > STACK || tape.len() > u16::MAX as usize {
            return Err(err(
                0,
                format!("too large: more than {STACK} pending operands"),
            ));
        }
        Ok(Compiled { tape })
    }

    /// True when it reads `slot`.
    pub fn reads(&self, slot: Slot) -> bool {
        let leaf = Operand::Var(slot);
        self.tape.iter().any(|op| match op {
            Op::Load(o) | Op::BinWith(_, o) | Op::Call2With(_, o) => *o == leaf,
            _ => false,
        })
    }

    /// Its value at state `x = [q, q̇, z]`, inputs `u`, disturbances `d` and
    /// time `t` (an index past a slice's end reads 0; the names resolved at
    /// compilation are within them). Inlined into the loop's derivative, so
    /// that the closed loop around an equation plant is one function, as
    /// around a built-in plant.
    #[inline(always)]
    pub fn eval<T: Scalar>(&self, x: &[T], u: &[T], d: &[T], t: T) -> T {
        let read = |s: &[T], i: u16| s.get(i as usize).copied().unwrap_or(T::ZERO);
        let operand = |o: Operand| match o {
            Operand::Const(v) => T::constant(v),
            Operand::Var(Slot::State(i)) => read(x, i),
            Operand::Var(Slot::Input(i)) => read(u, i),
            Operand::Var(Slot::Disturbance(i)) => read(d, i),
            Operand::Var(Slot::Time) => t,
        };
        // The depth was checked at compilation (`stack_depth`): the mask
        // changes no index, it only spares the bounds checks.
        const MASK: usize = STACK - 1;
        let mut stack = [T::ZERO; STACK];
        let mut top = 0usize;
        let mut acc = T::ZERO;
        for op in &self.tape {
            match *op {
                Op::Load(o) => {
                    stack[top & MASK] = acc;
                    top += 1;
                    acc = operand(o);
                }
                Op::Neg => acc = acc.neg(),
                Op::Bin(b) => {
                    top -= 1;
                    acc = binary(b, stack[top & MASK], acc);
                }
                Op::BinWith(b, o) => acc = binary(b, acc, operand(o)),
                Op::Call1(f) => acc = T::call1(f, acc),
                Op::Call2(f) => {
                    top -= 1;
                    acc = T::call2(f, stack[top & MASK], acc);
                }
                Op::Call2With(f, o) => acc = T::call2(f, acc, operand(o)),
            }
        }
        acc
    }
}

#[inline(always)]
fn binary<T: Scalar>(b: BinOp, x: T, y: T) -> T {
    match b {
        BinOp::Add => x.add(y),
        BinOp::Sub => x.sub(y),
        BinOp::Mul => x.mul(y),
        BinOp::Div => x.div(y),
        BinOp::Pow => T::call2(Func::Pow, x, y),
    }
}

/// Evaluates every subexpression without variables once.
fn fold(n: Node) -> Node {
    match n {
        Node::Neg(a) => match fold(*a) {
            Node::Num(v) => Node::Num(-v),
            a => Node::Neg(Box::new(a)),
        },
        Node::Bin(op, a, b) => match (fold(*a), fold(*b)) {
            (Node::Num(x), Node::Num(y)) => Node::Num(binary(op, x, y)),
            (a, b) => Node::Bin(op, Box::new(a), Box::new(b)),
        },
        Node::Call(f, args) => {
            let args: Vec<Node> = args.into_iter().map(fold).collect();
            match args.as_slice() {
                [Node::Num(x)] if f.arity() == 1 => Node::Num(f64::call1(f, *x)),
                [Node::Num(x), Node::Num(y)] => Node::Num(f64::call2(f, *x, *y)),
                _ => Node::Call(f, args),
            }
        }
        n => n,
    }
}

/// The node as an operand when it is a leaf.
fn leaf(n: &Node) -> Option<Operand> {
    match n {
        Node::Num(v) => Some(Operand::Const(*v)),
        Node::Var(slot) => Some(Operand::Var(*slot)),
        _ => None,
    }
}

/// Appends the instructions that leave `n` in the accumulator to `tape`.
/// A leaf right operand is read in place; so is a leaf left operand of `+`
/// and `*`, the operands swapped (both are commutative in IEEE arithmetic,
/// bit for bit, and so are their dual-number forms).
fn emit(n: &Node, tape: &mut Vec<Op>) {
    match n {
        Node::Num(_) | Node::Var(_) => {
            if let Some(o) = leaf(n) {
                tape.push(Op::Load(o));
            }
        }
        Node::Neg(a) => {
            emit(a, tape);
            tape.push(Op::Neg);
        }
        Node::Bin(op, a, b) => match (leaf(a), leaf(b)) {
            (_, Some(o)) => {
                emit(a, tape);
                tape.push(Op::BinWith(*op, o));
            }
            (Some(o), None) if matches!(op, BinOp::Add | BinOp::Mul) => {
                emit(b, tape);
                tape.push(Op::BinWith(*op, o));
            }
            _ => {
                emit(a, tape);
                emit(b, tape);
                tape.push(Op::Bin(*op));
            }
        },
        Node::Call(f, args) => match args.as_slice() {
            [a] => {
                emit(a, tape);
                tape.push(Op::Call1(*f));
            }
            [a, b] => match leaf(b) {
                Some(o) => {
                    emit(a, tape);
                    tape.push(Op::Call2With(*f, o));
                }
                None => {
                    emit(a, tape);
                    emit(b, tape);
                    tape.push(Op::Call2(*f));
                }
            },
            // (The parser checks every call's arity: one or two.)
            _ => tape.push(Op::Load(Operand::Const(f64::NAN))),
        },
    }
}

/// The most stack entries `tape` holds at once.
fn stack_depth(tape: &[Op]) -> usize {
    let (mut depth, mut most) = (0usize, 0usize);
    for op in tape {
        match op {
            Op::Load(_) => depth += 1,
            Op::Bin(_) | Op::Call2(_) => depth = depth.saturating_sub(1),
            _ => {}
        }
        most = most.max(depth);
    }
    most
}

/// A number the evaluator runs on: `f64`, or [`Dual`] for derivatives.
pub trait Scalar: Copy {
    /// Zero.
    const ZERO: Self;
    /// A constant (derivative zero).
    fn constant(v: f64) -> Self;
    /// `-self`.
    fn neg(self) -> Self;
    /// `self + y`.
    fn add(self, y: Self) -> Self;
    /// `self - y`.
    fn sub(self, y: Self) -> Self;
    /// `self · y`.
    fn mul(self, y: Self) -> Self;
    /// `self / y`.
    fn div(self, y: Self) -> Self;
    /// A function of one argument.
    fn call1(f: Func, x: Self) -> Self;
    /// A function of two arguments.
    fn call2(f: Func, x: Self, y: Self) -> Self;
}

/// `sign(x)`: `-1`, `0` or `1` (NaN stays NaN).
fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        x * 0.0
    }
}

impl Scalar for f64 {
    const ZERO: f64 = 0.0;
    #[inline(always)]
    fn constant(v: f64) -> f64 {
        v
    }
    #[inline(always)]
    fn neg(self) -> f64 {
        -self
    }
    #[inline(always)]
    fn add(self, y: f64) -> f64 {
        self + y
    }
    #[inline(always)]
    fn sub(self, y: f64) -> f64 {
        self - y
    }
    #[inline(always)]
    fn mul(self, y: f64) -> f64 {
        self * y
    }
    #[inline(always)]
    fn div(self, y: f64) -> f64 {
        self / y
    }
    #[inline]
    fn call1(f: Func, x: f64) -> f64 {
        match f {
            Func::Sin => x.sin(),
            Func::Cos => x.cos(),
            Func::Tan => x.tan(),
            Func::Asin => x.asin(),
            Func::Acos => x.acos(),
            Func::Atan => x.atan(),
            Func::Sinh => x.sinh(),
            Func::Cosh => x.cosh(),
            Func::Tanh => x.tanh(),
            Func::Exp => x.exp(),
            Func::Ln => x.ln(),
            Func::Log10 => x.log10(),
            Func::Sqrt => x.sqrt(),
            Func::Abs => x.abs(),
            Func::Sign => sign(x),
            // (Two-argument functions never reach here.)
            _ => f64::NAN,
        }
    }
    #[inline]
    fn call2(f: Func, x: f64, y: f64) -> f64 {
        match f {
            Func::Atan2 => x.atan2(y),
            Func::Min => x.min(y),
            Func::Max => x.max(y),
            Func::Pow => x.powf(y),
            Func::Sat => (x / y).clamp(-1.0, 1.0),
            _ => f64::NAN,
        }
    }
}

/// A dual number `v + d ε` (`ε² = 0`): evaluating on it carries the exact
/// derivative `d` along with the value `v` (forward-mode differentiation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dual {
    /// The value.
    pub v: f64,
    /// The derivative.
    pub d: f64,
}

impl Dual {
    /// The variable `v` of derivative `d` (1 for the one differentiated by).
    pub fn new(v: f64, d: f64) -> Dual {
        Dual { v, d }
    }

    /// `f(v)` with derivative `f'(v) · d`.
    fn chain(self, value: f64, slope: f64) -> Dual {
        Dual::new(value, slope * self.d)
    }
}

impl Scalar for Dual {
    const ZERO: Dual = Dual { v: 0.0, d: 0.0 };
    fn constant(v: f64) -> Dual {
        Dual::new(v, 0.0)
    }
    fn neg(self) -> Dual {
        Dual::new(-self.v, -self.d)
    }
    fn add(self, y: Dual) -> Dual {
        Dual::new(self.v + y.v, self.d + y.d)
    }
    fn sub(self, y: Dual) -> Dual {
        Dual::new(self.v - y.v, self.d - y.d)
    }
    fn mul(self, y: Dual) -> Dual {
        Dual::new(self.v * y.v, self.d * y.v + self.v * y.d)
    }
    fn div(self, y: Dual) -> Dual {
        Dual::new(self.v / y.v, (self.d * y.v - self.v * y.d) / (y.v * y.v))
    }
    fn call1(f: Func, x: Dual) -> Dual {
        let v = x.v;
        let value = f64::call1(f, v);
        let slope = match f {
            Func::Sin => v.cos(),
            Func::Cos => -v.sin(),
            Func::Tan => 1.0 / (v.cos() * v.cos()),
            Func::Asin => 1.0 / (1.0 - v * v).sqrt(),
            Func::Acos => -1.0 / (1.0 - v * v).sqrt(),
            Func::Atan => 1.0 / (1.0 + v * v),
            Func::Sinh => v.cosh(),
            Func::Cosh => v.sinh(),
            Func::Tanh => 1.0 - value * value,
            Func::Exp => value,
            Func::Ln => 1.0 / v,
            Func::Log10 => 1.0 / (v * std::f64::consts::LN_10),
            Func::Sqrt => 0.5 / value,
            Func::Abs => sign(v),
            _ => 0.0,
        };
        x.chain(value, slope)
    }
    fn call2(f: Func, x: Dual, y: Dual) -> Dual {
        let value = f64::call2(f, x.v, y.v);
        let d = match f {
            Func::Atan2 => (y.v * x.d - x.v * y.d) / (x.v * x.v + y.v * y.v),
            Func::Min => {
                if x.v <= y.v {
                    x.d
                } else {
                    y.d
                }
            }
            Func::Max => {
                if x.v >= y.v {
                    x.d
                } else {
                    y.d
                }
            }
            Func::Pow => pow_slope(x, y, value),
            Func::Sat => {
                let z = x.v / y.v;
                if z.abs() < 1.0 {
                    (x.d * y.v - x.v * y.d) / (y.v * y.v)
                } else {
                    0.0
                }
            }
            _ => f64::NAN,
        };
        Dual::new(value, d)
    }
}

/// The derivative of `a^b`: `b a^(b-1) a' + a^b ln(a) b'` (the second term
/// only where `b` varies, so that a constant exponent of a negative base
/// stays finite).
fn pow_slope(a: Dual, b: Dual, value: f64) -> f64 {
    let base = if a.d == 0.0 {
        0.0
    } else {
        b.v * a.v.powf(b.v - 1.0) * a.d
    };
    let exponent = if b.d == 0.0 {
        0.0
    } else {
        value * a.v.ln() * b.d
    };
    base + exponent
}

impl fmt::Display for Func {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(s: &str) -> Option<Name> {
        match s {
            "x" => Some(Name::Slot(Slot::State(0))),
            "y" => Some(Name::Slot(Slot::State(1))),
            "k" => Some(Name::Constant(3.0)),
            _ => None,
        }
    }

    fn compile(text: &str) -> Result<Compiled, ParseError> {
        Compiled::new(
            text,
            &Names {
                resolve: &names,
                listed: "x, y, k",
            },
        )
    }

    #[test]
    fn precedence_and_associativity_follow_the_grammar() {
        let x = [2.0, 0.5];
        let cases = [
            ("1 + 2 * 3", 7.0),
            ("-x^2", -4.0),
            ("2^3^2", 512.0),
            ("2^-1", 0.5),
            ("(1 + 2) * 3", 9.0),
            ("x - y - 1", 0.5),
            ("x / y / 2", 2.0),
            ("k * x", 6.0),
            ("min(x, y) + max(x, y)", 2.5),
            ("sat(x, 4)", 0.5),
            ("sat(-x, 1)", -1.0),
            ("sign(0) + sign(-x)", -1.0),
            ("atan2(1, 1) * 4", std::f64::consts::PI),
            ("1e-1 * 10", 1.0),
        ];
        for (text, want) in cases {
            let got = compile(text).expect(text).eval(&x, &[], &[], 0.0);
            assert!((got - want).abs() < 1e-15, "{text}: {got} vs {want}");
        }
    }

    #[test]
    fn bad_expressions_name_the_offending_token() {
        let cases = [
            ("x + z", 4, "unknown variable `z`"),
            ("foo(x)", 0, "unknown function `foo`"),
            ("atan2(x)", 0, "takes 2 argument(s), found 1"),
            ("sin(x, y)", 0, "takes 1 argument(s), found 2"),
            ("x +", 3, "unexpected end"),
            ("(x + 1", 6, "unclosed `(`"),
            ("x y", 2, "expected an operator"),
            ("x # 2", 2, "unexpected character `#`"),
            ("sin + 1", 0, "is a function"),
        ];
        for (text, offset, message) in cases {
            let e = compile(text).expect_err(text);
            assert_eq!(e.offset, offset, "{text}: {e:?}");
            assert!(e.message.contains(message), "{text}: {e:?}");
        }
    }

    /// Every function's dual derivative against a central difference.
    #[test]
    fn dual_derivatives_match_finite_differences() {
        let exprs = [
            "sin(x) * cos(y) + tan(x / 3)",
            "asin(y) + acos(y / 2) + atan(x)",
            "atan2(x, y + 2) + sinh(y) + cosh(x / 2) + tanh(3 * y)",
            "exp(y) + ln(x) + log10(x + 1) + sqrt(x)",
            "abs(y - 1) + min(x, y) + max(x, y)",
            "pow(x, y) + x ^ 3 + sat(y, 2) * sign(x) + (-x) ^ 2",
            "x / (1 + y ^ 2)",
        ];
        let at = [1.3, 0.4];
        let h = 1e-6;
        for text in exprs {
            let c = compile(text).expect(text);
            for var in 0..2 {
                let duals: Vec<Dual> = (0..2)
                    .map(|i| Dual::new(at[i], if i == var { 1.0 } else { 0.0 }))
                    .collect();
                let exact = c.eval(&duals, &[], &[], Dual::ZERO).d;
                let shifted = |s: f64| {
                    let mut x = at;
                    x[var] += s;
                    c.eval(&x, &[], &[], 0.0)
                };
                let fd = (shifted(h) - shifted(-h)) / (2.0 * h);
                assert!(
                    (exact - fd).abs() < 1e-6 * (1.0 + fd.abs()),
                    "{text} d/d{var}: {exact} vs {fd}"
                );
                let value = c.eval(&duals, &[], &[], Dual::ZERO).v;
                assert_eq!(value, c.eval(&at, &[], &[], 0.0), "{text}");
            }
        }
    }

    #[test]
    fn constants_fold_into_one_instruction() {
        let c = compile("2 * k + sin(0)").expect("constant");
        assert_eq!(c.tape, vec![Op::Load(Operand::Const(6.0))]);
        assert!(compile("x * 2").expect("x").reads(Slot::State(0)));
    }
}
