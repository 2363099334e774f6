//! How a [`Program`] is laid out as statements, the same for every language printed:
//! which temporaries get names (`s_q1`, `c_q1` for the sine and cosine of a coordinate,
//! `t0`, `t1`, … for the rest used more than once or output) and which are written
//! inline into their one use, and, for a big program, its split into parts that pass
//! values through a scratch array `w`.

use crate::cse::{Inst, Operand, Program};
use kanegen_frontend::symbolic::{Func, Op};

/// What a language's printer asks of the layout.
pub struct Rules<'a, S: AsRef<str>> {
    /// Coordinate names, in model order (for `s_q1`).
    pub coords: &'a [S],
    /// Name the operands of a selection (a printer that writes `if` as a statement-like
    /// expression over plain names).
    pub name_selected: bool,
    /// Leave out instructions nothing reads.
    pub drop_unused: bool,
    /// Split into parts of this many named temporaries when there are more; `None`: never.
    pub part_size: Option<usize>,
}

/// The layout of one program.
pub struct Layout {
    /// Temporaries written into their one use (or not at all) instead of being named.
    pub inline: Vec<bool>,
    /// The names of the other temporaries.
    pub names: Vec<Option<String>>,
    /// The named temporaries, in order.
    pub named: Vec<usize>,
    /// Split programs only: the part that computes each temporary.
    pub part: Vec<usize>,
    /// Split programs only: the slot of `w` a temporary is passed through.
    pub slot: Vec<Option<usize>>,
    /// Number of slots of `w`.
    pub n_slot: usize,
}

impl Layout {
    /// Names the temporaries of `prog` by `rules`. Outputs get names: one huge return
    /// expression overflows rustc's stack.
    pub fn new<S: AsRef<str>>(prog: &Program, rules: &Rules<'_, S>) -> Layout {
        let n = prog.insts.len();
        let uses = prog.uses();
        let mut is_output = vec![false; n];
        for o in &prog.outputs {
            if let Operand::Temp(t) = o {
                is_output[*t] = true;
            }
        }
        let mut selected = vec![false; n];
        for inst in prog.insts.iter().filter(|_| rules.name_selected) {
            if let Inst::Op(Op::If(_), args) = inst {
                for o in args {
                    if let Operand::Temp(t) = o {
                        selected[*t] = true;
                    }
                }
            }
        }
        let mut layout = Layout {
            inline: vec![false; n],
            names: vec![None; n],
            named: Vec::new(),
            part: vec![0; n],
            slot: vec![None; n],
            n_slot: 0,
        };
        let mut n_temp = 0usize;
        for (k, inst) in prog.insts.iter().enumerate() {
            if rules.drop_unused && uses[k] == 0 && !is_output[k] {
                layout.inline[k] = true;
                continue;
            }
            let trig_name = match inst {
                Inst::Call(f @ (Func::Sin | Func::Cos), Operand::Coord(i)) => Some(format!(
                    "{}_{}",
                    if *f == Func::Sin { "s" } else { "c" },
                    rules.coords[*i].as_ref()
                )),
                _ => None,
            };
            if trig_name.is_none() && uses[k] <= 1 && !is_output[k] && !selected[k] {
                layout.inline[k] = true;
                continue;
            }
            layout.names[k] = Some(trig_name.unwrap_or_else(|| {
                n_temp += 1;
                format!("t{}", n_temp - 1)
            }));
            layout.named.push(k);
        }
        if let Some(size) = rules.part_size
            && layout.named.len() > size
        {
            layout.assign_parts(prog, &is_output, size);
        }
        layout
    }

    /// Parts: named temporaries in order, `size` a part; an inlined instruction belongs
    /// to the part of its one consumer. A temporary read by a later part, and every
    /// output, gets a slot of `w`, in order of first such use.
    fn assign_parts(&mut self, prog: &Program, is_output: &[bool], size: usize) {
        let insts = &prog.insts;
        let n = insts.len();
        let mut consumer = vec![usize::MAX; n];
        for (j, inst) in insts.iter().enumerate() {
            for o in inst.operands() {
                if let Operand::Temp(t) = *o
                    && self.inline[t]
                {
                    consumer[t] = j;
                }
            }
        }
        let mut rank = vec![0; n];
        for (r, &k) in self.named.iter().enumerate() {
            rank[k] = r;
        }
        for k in (0..n).rev() {
            self.part[k] = if !self.inline[k] {
                rank[k] / size
            } else if consumer[k] == usize::MAX {
                0
            } else {
                self.part[consumer[k]]
            };
        }
        for (j, inst) in insts.iter().enumerate() {
            for o in inst.operands() {
                if let Operand::Temp(t) = *o
                    && !self.inline[t]
                    && self.part[j] > self.part[t]
                {
                    self.export(t);
                }
            }
        }
        for k in self.named.clone() {
            if is_output[k] {
                self.export(k);
            }
        }
    }

    /// Gives temporary `t` a slot of `w` if it has none yet.
    fn export(&mut self, t: usize) {
        if self.slot[t].is_none() {
            self.slot[t] = Some(self.n_slot);
            self.n_slot += 1;
        }
    }
}
