//! Arbitrary FMI call sequences driven by bytes: the body of the `fmi_calls` fuzz target
//! and of its corpus replay test. Invariant: whatever a host does, no call crashes, none
//! returns fmi2Fatal (nothing here injects faults), and every status is a valid fmi2Status.

use crate::{Fmu, Instance};

struct Bytes<'a>(&'a [u8]);

impl Bytes<'_> {
    fn u8(&mut self) -> Option<u8> {
        let (&b, rest) = self.0.split_first()?;
        self.0 = rest;
        Some(b)
    }
    fn f64(&mut self) -> Option<f64> {
        // Mostly plausible numbers, sometimes raw bit patterns (NaN, Inf, subnormals).
        let tag = self.u8()?;
        if tag < 200 {
            Some((tag as f64 - 100.0) * 0.05)
        } else {
            let mut b = [0u8; 8];
            for x in &mut b {
                *x = self.u8()?;
            }
            Some(f64::from_le_bytes(b))
        }
    }
}

/// Why a sequence failed the invariant.
#[derive(Debug)]
pub struct Violation(pub String);

fn check(op: &str, st: i32, inst: &Instance) -> Result<(), Violation> {
    if st == 4 || !(0..=3).contains(&st) {
        return Err(Violation(format!(
            "{op} returned {st}\n{}",
            inst.log_text()
        )));
    }
    Ok(())
}

/// Run the sequence encoded in `data` against `fmu`.
pub fn run(fmu: &Fmu, data: &[u8]) -> Result<(), Violation> {
    let mut b = Bytes(data);
    let mut inst = match fmu.instantiate("fuzz", None) {
        Ok(i) => i,
        Err(logs) => return Err(Violation(format!("instantiate failed: {logs:?}"))),
    };
    // Value references the FMU declares (any type), plus one that does not exist.
    let mut vrs: Vec<u32> = fmu
        .model_description
        .split("valueReference=\"")
        .skip(1)
        .filter_map(|r| r.split('"').next()?.parse().ok())
        .collect();
    vrs.push(7777);
    let pick = |x: u8| vrs[x as usize % vrs.len()];
    let mut t = 0.0f64;
    let mut states = Vec::new();
    while let Some(op) = b.u8() {
        let st = match op % 16 {
            0 => {
                let s = b.f64().unwrap_or(0.0);
                let r = inst.setup(s);
                if r == 0 {
                    t = s;
                }
                r
            }
            1 => inst.enter_init(),
            2 => inst.exit_init(),
            3 => {
                let h = b.f64().unwrap_or(0.1).abs().min(5.0);
                let r = inst.do_step(t, h);
                if r == 0 || r == 1 {
                    t += h;
                }
                r
            }
            4 => {
                let tt = b.f64().unwrap_or(0.0);
                let h = b.f64().unwrap_or(0.1);
                inst.do_step(tt, h)
            }
            5 => {
                let vr = pick(b.u8().unwrap_or(0));
                let v = b.f64().unwrap_or(0.0);
                inst.set_real(vr, v)
            }
            6 => {
                let vr = pick(b.u8().unwrap_or(0));
                inst.get_real(vr).0
            }
            7 => {
                let vr = pick(b.u8().unwrap_or(0));
                let v = b.u8().unwrap_or(0) as i32 - 128;
                inst.set_integer(vr, v).max(inst.set_boolean(vr, v != 0))
            }
            8 => {
                let vr = pick(b.u8().unwrap_or(0));
                // not a valid fault_injection spec, so no fault is ever armed
                inst.set_string(vr, "x\u{e9}%s%n")
                    .max(inst.get_string(vr).0)
            }
            9 => {
                let (r, s) = inst.get_state();
                if r == 0 {
                    states.push(s);
                }
                r
            }
            10 => match states.last() {
                Some(&s) => inst.set_state(s),
                None => inst.set_state(std::ptr::null_mut()),
            },
            11 => match states.pop() {
                Some(mut s) => inst.free_state(&mut s),
                None => 0,
            },
            12 => {
                let Some(&s) = states.last() else { continue };
                let (r, mut bytes) = inst.serialize(s);
                check("serialize", r, &inst)?;
                if let (Some(i), Some(x)) = (b.u8(), b.u8()) {
                    if !bytes.is_empty() && i % 2 == 0 {
                        let k = i as usize % bytes.len();
                        bytes[k] ^= x;
                    }
                }
                let (r, s2) = inst.deserialize(&bytes);
                if r == 0 {
                    states.push(s2);
                }
                r
            }
            13 => inst.terminate(),
            14 => inst.reset(),
            _ => {
                // free and start over
                for mut s in states.drain(..) {
                    inst.free_state(&mut s);
                }
                drop(inst);
                t = 0.0;
                inst = match fmu.instantiate("fuzz", None) {
                    Ok(i) => i,
                    Err(_) => return Err(Violation("re-instantiate failed".into())),
                };
                0
            }
        };
        check(&format!("op {}", op % 16), st, &inst)?;
    }
    for mut s in states.drain(..) {
        inst.free_state(&mut s);
    }
    Ok(())
}
