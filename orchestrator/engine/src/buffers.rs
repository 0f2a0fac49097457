//! Per-component value buffers, one vector per FMI space, shared by the master (which fills
//! them) and the observers (which read them), so neither module imports the other.

use crate::slave::{Slave, SlaveError, Space, Value, ValueRef};
use crate::transform::Conversion;

/// Values read from (or written to) one component, per space, with their value references.
#[derive(Debug, Clone, Default)]
pub(crate) struct Buffers {
    pub real_vrs: Vec<ValueRef>,
    pub real: Vec<f64>,
    pub int_vrs: Vec<ValueRef>,
    pub int: Vec<i64>,
    pub bool_vrs: Vec<ValueRef>,
    pub bool: Vec<bool>,
    pub str_vrs: Vec<ValueRef>,
    pub str: Vec<String>,
}

impl Buffers {
    /// Copies `src`'s value at `(space, from)` into this buffer's slot `to` (no allocation:
    /// strings reuse their buffer).
    #[inline]
    pub(crate) fn copy_slot(&mut self, space: Space, to: usize, src: &Buffers, from: usize) {
        match space {
            Space::Real => self.real[to] = src.real[from],
            Space::Integer => self.int[to] = src.int[from],
            Space::Boolean => self.bool[to] = src.bool[from],
            Space::String => self.str[to].clone_from(&src.str[from]),
        }
    }

    /// [`Buffers::copy_slot`] through a connection's conversion, if it has one.
    #[inline]
    pub(crate) fn copy_slot_converted(
        &mut self,
        space: Space,
        to: usize,
        src: &Buffers,
        from: usize,
        conversion: Option<&Conversion>,
    ) {
        match conversion {
            None => self.copy_slot(space, to, src, from),
            Some(c) => match space {
                Space::Real => self.real[to] = c.real(src.real[from]),
                Space::Integer => self.int[to] = c.integer(src.int[from]),
                Space::Boolean => self.bool[to] = c.boolean(src.bool[from]),
                Space::String => self.str[to].clone_from(&src.str[from]),
            },
        }
    }

    pub(crate) fn slot(&self, space: Space, vr: ValueRef) -> Option<usize> {
        let vrs = match space {
            Space::Real => &self.real_vrs,
            Space::Integer => &self.int_vrs,
            Space::Boolean => &self.bool_vrs,
            Space::String => &self.str_vrs,
        };
        vrs.iter().position(|&v| v == vr)
    }

    pub(crate) fn push(&mut self, space: Space, vr: ValueRef, start: Option<&Value>) -> usize {
        match space {
            Space::Real => {
                self.real_vrs.push(vr);
                self.real.push(match start {
                    Some(Value::Real(x)) => *x,
                    _ => 0.0,
                });
                self.real.len() - 1
            }
            Space::Integer => {
                self.int_vrs.push(vr);
                self.int.push(match start {
                    Some(Value::Integer(x)) => *x,
                    _ => 0,
                });
                self.int.len() - 1
            }
            Space::Boolean => {
                self.bool_vrs.push(vr);
                self.bool.push(matches!(start, Some(Value::Boolean(true))));
                self.bool.len() - 1
            }
            Space::String => {
                self.str_vrs.push(vr);
                self.str.push(match start {
                    Some(Value::String(s)) => s.clone(),
                    _ => String::new(),
                });
                self.str.len() - 1
            }
        }
    }

    pub(crate) fn read(&mut self, slave: &mut dyn Slave) -> Result<(), SlaveError> {
        if !self.real_vrs.is_empty() {
            slave.get_real(&self.real_vrs, &mut self.real)?;
        }
        if !self.int_vrs.is_empty() {
            slave.get_integer(&self.int_vrs, &mut self.int)?;
        }
        if !self.bool_vrs.is_empty() {
            slave.get_boolean(&self.bool_vrs, &mut self.bool)?;
        }
        if !self.str_vrs.is_empty() {
            slave.get_string(&self.str_vrs, &mut self.str)?;
        }
        Ok(())
    }

    pub(crate) fn write(&self, slave: &mut dyn Slave) -> Result<(), SlaveError> {
        if !self.real_vrs.is_empty() {
            slave.set_real(&self.real_vrs, &self.real)?;
        }
        if !self.int_vrs.is_empty() {
            slave.set_integer(&self.int_vrs, &self.int)?;
        }
        if !self.bool_vrs.is_empty() {
            slave.set_boolean(&self.bool_vrs, &self.bool)?;
        }
        if !self.str_vrs.is_empty() {
            slave.set_string(&self.str_vrs, &self.str)?;
        }
        Ok(())
    }
}
