//! Example firmware: the `sbs-ecu` steering controller on an STM32F407 (Cortex-M4F)
//! board, through `sbs_ecu::hal` (docs/ecu.md, "On hardware").
//!
//! Every 1 ms (SysTick) it reads the board's inputs, steps the ECU with the time since
//! power-up and drives the outputs. Pin map (an example wiring, not a product's):
//!
//! - digital inputs, pulled down, high = contact closed: PB0/PB1 b1 stop/start, PB2/PB3
//!   b2 stop/start, PB4/PB5 aux left/right, PB6–PB9 P1–P4, PB10 engine running;
//! - analogue (ADC1): PA0/PA1 main/aux supply dividers, PA2–PA7 the coil drivers'
//!   current sense (S-A, S-B, aux S-A, aux S-B, V1, V2), PC1 the WAS, PC2 the pressure
//!   transducer (ADC channels 0–7, 11, 12);
//! - coil drivers' PWM inputs, 20 kHz: PE9/PE11/PE13/PE14 (TIM1 CH1–CH4, AF1) S-A,
//!   S-B, aux S-A, aux S-B; PC6/PC7 (TIM3 CH1/CH2, AF2) V1, V2. TIM1's remapped pins on
//!   port E leave PA8–PA12 to USB and the MCO; TIM3's port C pins are the ones free of
//!   the ADC (PA6/PA7) and the switch inputs (PB4/PB5);
//! - outputs: PD6–PD11 the coil drivers' reverse (fast-decay) inputs, PD12 the
//!   auxiliary motor relay, PD13 the warning lamp, PD14 the buzzer, PD15 the boost
//!   rail's enable (high = the 48 V rail on the coil drivers instead of the 24 V bus).
//!
//! The board needs pull-downs on the PWM, reverse and boost-enable lines, so every
//! driver is off and the rail disconnected while the MCU is in reset.
//!
//! PWM at 20 kHz: the 18 Ω / 0.18 H coil's L/R of 10 ms is 200 periods, so the current
//! ripple is under 2 mA peak to peak (24 V × ¼ / (0.18 H × 20 kHz), at the worst duty ½)
//! and the once-a-millisecond current sense reads the mean; 20 kHz is above hearing, so
//! a held valve does not whistle, and still slow enough for the drivers' switching
//! losses not to matter (84 MHz timer clock: 4200 counts a period, finer than the
//! adapter's per-mille duty). The compare registers are not preloaded, so a duty acts
//! at once: the adapter's order of writes (duties lowered before the boost rail goes
//! on, rail off before duties rise) then holds for the voltages too.
//!
//! The analogue inputs are single conversions of ADC1 at 3.3 V reference, register by
//! register ([`AdcChannel`]), since the HAL's ADC is typed per pin. Guidance messages
//! would come from a CAN or serial stack, which this example does not have.
#![no_std]
#![no_main]

use core::convert::Infallible;
use cortex_m::peripheral::syst::SystClkSource;
use cortex_m_rt::entry;
use embedded_hal::pwm::SetDutyCycle;
use panic_halt as _;
use sbs_control::Controller;
use sbs_ecu::hal::{AnalogIn, BoardInputs, BoardOutputs, BoostRail, Calibration};
use sbs_ecu::Ecu;
use stm32f4xx_hal::gpio::{ErasedPin, Input, Output};
use stm32f4xx_hal::timer::pwm::ErasedChannel;
use stm32f4xx_hal::{pac, prelude::*};

/// The core clock, Hz: 84 MHz from the HSI through the PLL.
const SYSCLK_HZ: u32 = 84_000_000;

/// PWM frequency of the coil drivers, Hz (see the header).
const COIL_PWM_HZ: u32 = 20_000;

/// A coil driver's PWM channel, on TIM1 or TIM3: the adapter takes one channel type
/// for all six coils, and the HAL's erased channels are typed by their timer. Both
/// implement embedded-hal 1.0's `SetDutyCycle`; this forwards to them.
enum CoilPwm {
    Tim1(ErasedChannel<pac::TIM1>),
    Tim3(ErasedChannel<pac::TIM3>),
}

impl embedded_hal::pwm::ErrorType for CoilPwm {
    type Error = Infallible;
}

impl SetDutyCycle for CoilPwm {
    fn max_duty_cycle(&self) -> u16 {
        match self {
            CoilPwm::Tim1(ch) => ch.max_duty_cycle(),
            CoilPwm::Tim3(ch) => ch.max_duty_cycle(),
        }
    }
    fn set_duty_cycle(&mut self, duty: u16) -> Result<(), Infallible> {
        match self {
            CoilPwm::Tim1(ch) => ch.set_duty_cycle(duty),
            CoilPwm::Tim3(ch) => ch.set_duty_cycle(duty),
        }
    }
}

/// One ADC1 channel, read by a single software-started conversion (12 bit, 3.3 V).
struct AdcChannel(u8);

impl AnalogIn for AdcChannel {
    type Error = Infallible;
    fn read_volts(&mut self) -> Result<f64, Infallible> {
        // SAFETY: ADC1 is used by this loop only, one conversion at a time.
        let adc = unsafe { &*pac::ADC1::ptr() };
        adc.sqr3().write(|w| unsafe { w.sq1().bits(self.0) });
        adc.cr2().modify(|_, w| w.swstart().set_bit());
        while adc.sr().read().eoc().bit_is_clear() {}
        let counts = adc.dr().read().data().bits();
        Ok(f64::from(counts) * 3.3 / 4095.0)
    }
}

#[entry]
fn main() -> ! {
    let (Some(dp), Some(cp)) = (pac::Peripherals::take(), cortex_m::Peripherals::take()) else {
        // taken twice: cannot happen at reset; sleep rather than steer blind
        loop {
            cortex_m::asm::wfi();
        }
    };
    // ADC1: clock on, longest sample time on every channel, converter on
    dp.RCC.apb2enr().modify(|_, w| w.adc1en().set_bit());
    dp.ADC1.smpr2().write(|w| unsafe { w.bits(0x3FFF_FFFF) });
    dp.ADC1.smpr1().write(|w| unsafe { w.bits(0x07FF_FFFF) });
    dp.ADC1.cr2().modify(|_, w| w.adon().set_bit());

    let rcc = dp.RCC.constrain();
    let clocks = rcc.cfgr.sysclk(SYSCLK_HZ.Hz()).freeze();
    let (ga, gb, gc, gd, ge) = (
        dp.GPIOA.split(),
        dp.GPIOB.split(),
        dp.GPIOC.split(),
        dp.GPIOD.split(),
        dp.GPIOE.split(),
    );

    let i = |p: ErasedPin<Input>| p;
    let inputs: [ErasedPin<Input>; 11] = [
        i(gb.pb0.into_pull_down_input().erase()),
        i(gb.pb1.into_pull_down_input().erase()),
        i(gb.pb2.into_pull_down_input().erase()),
        i(gb.pb3.into_pull_down_input().erase()),
        i(gb.pb4.into_pull_down_input().erase()),
        i(gb.pb5.into_pull_down_input().erase()),
        i(gb.pb6.into_pull_down_input().erase()),
        i(gb.pb7.into_pull_down_input().erase()),
        i(gb.pb8.into_pull_down_input().erase()),
        i(gb.pb9.into_pull_down_input().erase()),
        i(gb.pb10.into_pull_down_input().erase()),
    ];
    let [b1s, b1o, b2s, b2o, al, ar, p1, p2, p3, p4, engine] = inputs;
    // the analogue pins in analogue mode (the typed pins are not needed after this)
    let _ = (
        ga.pa0.into_analog(),
        ga.pa1.into_analog(),
        ga.pa2.into_analog(),
        ga.pa3.into_analog(),
        ga.pa4.into_analog(),
        ga.pa5.into_analog(),
        ga.pa6.into_analog(),
        ga.pa7.into_analog(),
        gc.pc1.into_analog(),
        gc.pc2.into_analog(),
    );
    let mut board_in = BoardInputs {
        b1: [b1s, b1o],
        b2: [b2s, b2o],
        aux: [al, ar],
        photo: [p1, p2, p3, p4],
        engine,
        supply: [AdcChannel(0), AdcChannel(1)],
        coil_current: [
            AdcChannel(2),
            AdcChannel(3),
            AdcChannel(4),
            AdcChannel(5),
            AdcChannel(6),
            AdcChannel(7),
        ],
        was: Some(AdcChannel(11)),
        pressure: Some(AdcChannel(12)),
    };
    // the coil drivers' PWM: TIM1 CH1–CH4 and TIM3 CH1/CH2 at 20 kHz, duty 0 from
    // reset; the managers are kept (they own the timers) for as long as main runs
    let (_tim1, (t1c1, t1c2, t1c3, t1c4)) = dp.TIM1.pwm_hz(COIL_PWM_HZ.Hz(), &clocks);
    let (_tim3, (t3c1, t3c2, ..)) = dp.TIM3.pwm_hz(COIL_PWM_HZ.Hz(), &clocks);
    let mut coil_pwm = [
        CoilPwm::Tim1(t1c1.with(ge.pe9).erase()),
        CoilPwm::Tim1(t1c2.with(ge.pe11).erase()),
        CoilPwm::Tim1(t1c3.with(ge.pe13).erase()),
        CoilPwm::Tim1(t1c4.with(ge.pe14).erase()),
        CoilPwm::Tim3(t3c1.with(gc.pc6).erase()),
        CoilPwm::Tim3(t3c2.with(gc.pc7).erase()),
    ];
    // no compare preload: a new duty acts at once, not at the next update event
    // (SAFETY: the channels' own mode bits are kept; nothing else writes CCMRx)
    let (tim1, tim3) = unsafe { (&*pac::TIM1::ptr(), &*pac::TIM3::ptr()) };
    tim1.ccmr1_output()
        .modify(|_, w| w.oc1pe().clear_bit().oc2pe().clear_bit());
    tim1.ccmr2_output()
        .modify(|_, w| w.oc3pe().clear_bit().oc4pe().clear_bit());
    tim3.ccmr1_output()
        .modify(|_, w| w.oc1pe().clear_bit().oc2pe().clear_bit());
    for ch in &mut coil_pwm {
        let _ = ch.set_duty_cycle_fully_off();
        match ch {
            CoilPwm::Tim1(c) => c.enable(),
            CoilPwm::Tim3(c) => c.enable(),
        }
    }
    let o = |p: ErasedPin<Output>| OnOffPin(p);
    let mut board_out = BoardOutputs {
        coil_pwm,
        coil_reverse: [
            o(gd.pd6.into_push_pull_output().erase()),
            o(gd.pd7.into_push_pull_output().erase()),
            o(gd.pd8.into_push_pull_output().erase()),
            o(gd.pd9.into_push_pull_output().erase()),
            o(gd.pd10.into_push_pull_output().erase()),
            o(gd.pd11.into_push_pull_output().erase()),
        ],
        boost: Some(BoostRail::new(o(gd.pd15.into_push_pull_output().erase()))),
        motor: o(gd.pd12.into_push_pull_output().erase()),
        lamp: o(gd.pd13.into_push_pull_output().erase()),
        buzzer: o(gd.pd14.into_push_pull_output().erase()),
    };

    // 1 ms SysTick from the core clock
    let mut syst = cp.SYST;
    syst.set_clock_source(SystClkSource::Core);
    syst.set_reload(SYSCLK_HZ / 1000 - 1);
    syst.clear_current();
    syst.enable_counter();

    let cal = Calibration::default();
    let mut ecu = Ecu::default();
    let mut ms: u32 = 0;
    loop {
        while !syst.has_wrapped() {}
        ms = ms.wrapping_add(1);
        if let Ok(inputs) = board_in.read(&cal) {
            let out = ecu.step(f64::from(ms) * 1e-3, &inputs);
            // a failed write leaves the pins as they were; the coil diagnostics then
            // see the mismatch between command and current
            let _ = board_out.write(&out);
        }
    }
}

/// An output pin as embedded-hal 1.0's `OutputPin` with an infallible error.
struct OnOffPin(ErasedPin<Output>);

impl embedded_hal::digital::ErrorType for OnOffPin {
    type Error = Infallible;
}

impl embedded_hal::digital::OutputPin for OnOffPin {
    fn set_high(&mut self) -> Result<(), Infallible> {
        self.0.set_high();
        Ok(())
    }
    fn set_low(&mut self) -> Result<(), Infallible> {
        self.0.set_low();
        Ok(())
    }
}
