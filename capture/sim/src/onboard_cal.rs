//! The simulated IRF1 IMU's calibration memory: staged and stored register banks per
//! instrument and range (commands of [`imurig_protocol::calreg`]), and the on-board
//! correction `calibrated = C * (raw - b)` applied to outgoing frames when enabled.
//!
//! The correction works as a device's firmware would: on the quantized counts, through the
//! nominal conversion to SI. A calibrated frame is sent at [`CALIBRATED_BITS`] of resolution
//! (its `adc_bits` field says so, and the nominal conversion follows it), so that the
//! correction of a coarse sensor (10 bits) is not rounded to its coarse step again; the
//! other instrument's counts are rescaled exactly.

use std::collections::BTreeMap;

use imurig_protocol::calreg::{BANK_LEN, CalCommand, Instrument, read_answer};
use imurig_protocol::irf1::{FLAG_ACCEL_CAL, FLAG_GYRO_CAL, ImuFrame, lsb_per_unit};
use imurig_schemas::units::{DEG_TO_RAD, STANDARD_GRAVITY_MPS2};

type Bank = [f32; BANK_LEN as usize];

/// Resolution of a calibrated frame, bits.
pub const CALIBRATED_BITS: u8 = 16;

/// Identity `C`, zero `b`: what an unwritten bank holds.
fn factory_bank() -> Bank {
    let mut b = [0f32; BANK_LEN as usize];
    b[0] = 1.0;
    b[4] = 1.0;
    b[8] = 1.0;
    b
}

/// Calibration memory of one simulated IMU.
#[derive(Debug, Clone, Default)]
pub struct OnboardCal {
    staged: BTreeMap<(Instrument, u16), Bank>,
    stored: BTreeMap<(Instrument, u16), Bank>,
    enabled: bool,
    /// Fault knob: the next register write arrives with its lowest bit flipped (a bit error
    /// in transit that still parses).
    pub corrupt_next_write: bool,
}

/// What the device answers to a calibration command.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Answer {
    /// `OK`.
    Ok,
    /// `ERR`.
    Err,
    /// A text line (a register's value).
    Text(String),
}

impl OnboardCal {
    /// Handles `cmd` for a device offering `ranges(instrument)`; `streaming` devices refuse.
    pub fn handle(
        &mut self,
        cmd: CalCommand,
        streaming: bool,
        offers: impl Fn(Instrument, u16) -> bool,
    ) -> Answer {
        if streaming {
            return Answer::Err;
        }
        match cmd {
            CalCommand::Write {
                instrument,
                range,
                reg,
                bits,
            } => {
                if !offers(instrument, range) {
                    return Answer::Err;
                }
                let bits = if std::mem::take(&mut self.corrupt_next_write) {
                    bits ^ 1
                } else {
                    bits
                };
                let value = f32::from_bits(bits);
                if !value.is_finite() {
                    return Answer::Err;
                }
                let bank = self
                    .staged
                    .entry((instrument, range))
                    .or_insert_with(factory_bank);
                bank[usize::from(reg)] = value;
                Answer::Ok
            }
            CalCommand::Read {
                instrument,
                range,
                reg,
            } => {
                if !offers(instrument, range) {
                    return Answer::Err;
                }
                let bank = self
                    .staged
                    .get(&(instrument, range))
                    .copied()
                    .unwrap_or_else(factory_bank);
                Answer::Text(read_answer(bank[usize::from(reg)].to_bits()))
            }
            CalCommand::Store => {
                self.stored.clone_from(&self.staged);
                Answer::Ok
            }
            CalCommand::Enable(on) => {
                self.enabled = on;
                Answer::Ok
            }
        }
    }

    /// Whether a stored calibration is applied to the stream.
    pub fn enabled(&self) -> bool {
        self.enabled
    }

    /// Applies the stored banks for the frame's ranges (when enabled), sets the calibrated
    /// flags and the output resolution.
    pub fn apply(&self, frame: &mut ImuFrame) {
        if !self.enabled {
            return;
        }
        let accel = self.stored.get(&(Instrument::Accel, frame.accel_range_g));
        let gyro = self.stored.get(&(Instrument::Gyro, frame.gyro_range_dps));
        if accel.is_none() && gyro.is_none() {
            return;
        }
        let bits_in = frame.adc_bits;
        let out = CALIBRATED_BITS.max(bits_in);
        let accel_range = f64::from(frame.accel_range_g);
        let gyro_range = f64::from(frame.gyro_range_dps);
        let a_in = lsb_per_unit(bits_in, accel_range) / STANDARD_GRAVITY_MPS2;
        let a_out = lsb_per_unit(out, accel_range) / STANDARD_GRAVITY_MPS2;
        let g_in = lsb_per_unit(bits_in, gyro_range) / DEG_TO_RAD;
        let g_out = lsb_per_unit(out, gyro_range) / DEG_TO_RAD;
        let identity = factory_bank();
        frame.accel = correct(frame.accel, accel.unwrap_or(&identity), a_in, a_out, out);
        frame.gyro = correct(frame.gyro, gyro.unwrap_or(&identity), g_in, g_out, out);
        frame.adc_bits = out;
        if accel.is_some() {
            frame.flags |= FLAG_ACCEL_CAL;
        }
        if gyro.is_some() {
            frame.flags |= FLAG_GYRO_CAL;
        }
    }
}

/// `C * (raw - b)` on counts: in with `cps_in` counts per SI unit, out with `cps_out`,
/// rounded and clipped to an ADC of `bits_out`.
fn correct(counts: [i16; 3], bank: &Bank, cps_in: f64, cps_out: f64, bits_out: u8) -> [i16; 3] {
    let raw: [f64; 3] = counts.map(|c| f64::from(c) / cps_in);
    let d: [f64; 3] = std::array::from_fn(|k| raw[k] - f64::from(bank[9 + k]));
    let half = f64::from(1u32 << (u32::from(bits_out.clamp(2, 16)) - 1));
    std::array::from_fn(|i| {
        let y: f64 = (0..3).map(|j| f64::from(bank[3 * i + j]) * d[j]).sum();
        // Clipped to the ADC's span first, so the cast cannot overflow.
        (y * cps_out).round().clamp(-half, half - 1.0) as i16
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use imurig_protocol::calreg::{bank_values, parse_command, write_command};

    fn write_bank(cal: &mut OnboardCal, instrument: Instrument, range: u16, bank: &Bank) {
        for (reg, v) in bank.iter().enumerate() {
            let cmd = parse_command(&write_command(instrument, range, reg as u8, *v)).unwrap();
            assert_eq!(cal.handle(cmd, false, |_, _| true), Answer::Ok);
        }
    }

    #[test]
    fn a_stored_bank_corrects_the_stream_and_flags_it() {
        let mut cal = OnboardCal::default();
        let c = [[0.5, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 2.0]];
        let bank = bank_values(&c, &[1.0, 0.0, 0.0]);
        write_bank(&mut cal, Instrument::Accel, 2, &bank);
        let mut frame = ImuFrame {
            accel: [4000, 1000, 1000],
            gyro: [10, 20, 30],
            accel_range_g: 2,
            gyro_range_dps: 250,
            adc_bits: 16,
            ..ImuFrame::default()
        };
        let before = frame;
        cal.apply(&mut frame);
        assert_eq!(frame, before, "nothing applied before CS and CE1");
        assert_eq!(
            cal.handle(CalCommand::Store, false, |_, _| true),
            Answer::Ok
        );
        assert_eq!(
            cal.handle(CalCommand::Enable(true), false, |_, _| true),
            Answer::Ok
        );
        cal.apply(&mut frame);
        let cps = 16384.0 / STANDARD_GRAVITY_MPS2;
        let expect_x = ((4000.0 / cps - 1.0) * 0.5 * cps).round() as i16;
        assert_eq!(frame.accel, [expect_x, 1000, 2000]);
        assert_eq!(frame.gyro, before.gyro, "no gyro bank stored");
        assert_eq!(frame.flags, FLAG_ACCEL_CAL);
        assert_eq!(frame.adc_bits, 16);
    }

    #[test]
    fn a_coarse_sensor_is_sent_calibrated_at_16_bits_and_the_other_instrument_rescaled() {
        let mut cal = OnboardCal::default();
        let c = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let lsb = 250.0 / 512.0 * DEG_TO_RAD; // one count of a 10-bit 250 deg/s gyro
        write_bank(
            &mut cal,
            Instrument::Gyro,
            250,
            &bank_values(&c, &[0.3 * lsb, 0.0, 0.0]),
        );
        cal.handle(CalCommand::Store, false, |_, _| true);
        cal.handle(CalCommand::Enable(true), false, |_, _| true);
        let mut frame = ImuFrame {
            accel: [100, -3, 511],
            gyro: [0, 7, -512],
            accel_range_g: 2,
            gyro_range_dps: 250,
            adc_bits: 10,
            ..ImuFrame::default()
        };
        cal.apply(&mut frame);
        assert_eq!(frame.adc_bits, 16);
        assert_eq!(frame.flags, FLAG_GYRO_CAL);
        // 0.3 of a coarse count removed: -0.3 * 64 fine counts, not rounded to 0
        assert_eq!(frame.gyro, [-19, 7 * 64, -512 * 64]);
        assert_eq!(frame.accel, [100 * 64, -3 * 64, 511 * 64]);
    }

    #[test]
    fn writes_are_refused_while_streaming_or_for_ranges_not_offered() {
        let mut cal = OnboardCal::default();
        let cmd = parse_command(&write_command(Instrument::Gyro, 250, 0, 1.0)).unwrap();
        assert_eq!(cal.handle(cmd, true, |_, _| true), Answer::Err);
        assert_eq!(cal.handle(cmd, false, |_, r| r != 250), Answer::Err);
        let nan = parse_command(&write_command(Instrument::Gyro, 250, 0, f32::NAN)).unwrap();
        assert_eq!(cal.handle(nan, false, |_, _| true), Answer::Err);
    }

    #[test]
    fn a_corrupted_write_reads_back_different() {
        let mut cal = OnboardCal {
            corrupt_next_write: true,
            ..OnboardCal::default()
        };
        let v = 1.000_1_f32;
        let cmd = parse_command(&write_command(Instrument::Accel, 2, 0, v)).unwrap();
        assert_eq!(cal.handle(cmd, false, |_, _| true), Answer::Ok);
        let read = parse_command("CRA2,00").unwrap();
        let Answer::Text(t) = cal.handle(read, false, |_, _| true) else {
            panic!("no text answer");
        };
        assert_ne!(t, read_answer(v.to_bits()));
    }
}
