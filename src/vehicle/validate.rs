//! Physical checks of a parsed vehicle file. Each problem names the field
//! path (`engine.full_load.speed_rpm[3]`) so the loader can point at it.

// NaN must fail the checks: `!(x > y)` is deliberate.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::spec::*;

/// One problem in a vehicle file.
#[derive(Clone, Debug, PartialEq)]
pub struct Issue {
    /// Dotted field path, with `[i]` for sequence elements.
    pub path: String,
    pub message: String,
}

struct Checker {
    out: Vec<Issue>,
}

impl Checker {
    fn err(&mut self, path: impl Into<String>, message: impl Into<String>) {
        self.out.push(Issue {
            path: path.into(),
            message: message.into(),
        });
    }

    fn finite(&mut self, path: &str, x: f64) -> bool {
        if !x.is_finite() {
            self.err(path, format!("must be a finite number, is {x}"));
            false
        } else {
            true
        }
    }

    fn positive(&mut self, path: &str, x: f64) {
        if self.finite(path, x) && x <= 0.0 {
            self.err(path, format!("must be > 0, is {x}"));
        }
    }

    fn non_negative(&mut self, path: &str, x: f64) {
        if self.finite(path, x) && x < 0.0 {
            self.err(path, format!("must be >= 0, is {x}"));
        }
    }

    fn range(&mut self, path: &str, x: f64, lo: f64, hi: f64) {
        if self.finite(path, x) && !(lo..=hi).contains(&x) {
            self.err(path, format!("must be within [{lo}, {hi}], is {x}"));
        }
    }

    /// Efficiency: 0 < η ≤ 1.
    fn efficiency(&mut self, path: &str, x: f64) {
        if self.finite(path, x) && !(x > 0.0 && x <= 1.0) {
            self.err(path, format!("an efficiency must be > 0 and <= 1, is {x}"));
        }
    }

    /// Strictly increasing, finite, non-empty axis. Returns false if bad.
    fn axis(&mut self, path: &str, v: &[f64]) -> bool {
        if v.is_empty() {
            self.err(path, "axis is empty");
            return false;
        }
        for (i, x) in v.iter().enumerate() {
            if !self.finite(&format!("{path}[{i}]"), *x) {
                return false;
            }
            if i > 0 && !(*x > v[i - 1]) {
                self.err(
                    format!("{path}[{i}]"),
                    format!("axis must be strictly increasing: {x} follows {}", v[i - 1]),
                );
                return false;
            }
        }
        true
    }

    fn same_len(&mut self, path: &str, what: &str, n: usize, axis: &str, m: usize) -> bool {
        if n != m {
            self.err(
                path,
                format!("table shape mismatch: {what} has {n} values but `{axis}` has {m} points"),
            );
            false
        } else {
            true
        }
    }

    /// A curve y(x): axis + same length + finite values.
    fn curve(&mut self, base: &str, xname: &str, x: &[f64], yname: &str, y: &[f64]) -> bool {
        let ok = self.axis(&format!("{base}.{xname}"), x);
        let ok2 = self.same_len(
            &format!("{base}.{yname}"),
            &format!("`{yname}`"),
            y.len(),
            xname,
            x.len(),
        );
        let mut ok3 = true;
        for (i, v) in y.iter().enumerate() {
            ok3 &= self.finite(&format!("{base}.{yname}[{i}]"), *v);
        }
        ok && ok2 && ok3
    }

    /// A 2-D map as rows over the first axis.
    #[allow(clippy::too_many_arguments)]
    fn map2(
        &mut self,
        base: &str,
        xname: &str,
        x: &[f64],
        yname: &str,
        y: &[f64],
        zname: &str,
        z: &[Vec<f64>],
    ) -> bool {
        let ok = self.axis(&format!("{base}.{xname}"), x) & self.axis(&format!("{base}.{yname}"), y);
        let mut ok2 = self.same_len(
            &format!("{base}.{zname}"),
            &format!("`{zname}` (rows)"),
            z.len(),
            xname,
            x.len(),
        );
        for (i, row) in z.iter().enumerate() {
            ok2 &= self.same_len(
                &format!("{base}.{zname}[{i}]"),
                &format!("row {i} of `{zname}`"),
                row.len(),
                yname,
                y.len(),
            );
            for (j, v) in row.iter().enumerate() {
                ok2 &= self.finite(&format!("{base}.{zname}[{i}][{j}]"), *v);
            }
        }
        ok && ok2
    }

    fn torque_curve(&mut self, base: &str, c: &TorqueCurve, sign: f64) {
        if self.curve(base, "speed_rpm", &c.speed_rpm, "torque_nm", &c.torque_nm) {
            for (i, t) in c.torque_nm.iter().enumerate() {
                if t * sign < 0.0 {
                    let need = if sign > 0.0 { ">= 0" } else { "<= 0" };
                    self.err(
                        format!("{base}.torque_nm[{i}]"),
                        format!("torque must be {need}, is {t}"),
                    );
                }
            }
            if let Some(x) = c.speed_rpm.first() {
                if *x < 0.0 {
                    self.err(format!("{base}.speed_rpm[0]"), "speed must be >= 0");
                }
            }
        }
    }
}

fn interp(x: &[f64], y: &[f64], q: f64) -> f64 {
    crate::physics::map::Table1::new(x.to_vec(), y.to_vec())
        .map(|t| t.eval(q))
        .unwrap_or(f64::NAN)
}

/// All physical problems of `v` (empty when it is consistent).
pub fn validate(v: &VehicleSpec) -> Vec<Issue> {
    let mut c = Checker { out: Vec::new() };
    if v.name.trim().is_empty() {
        c.err("name", "must not be empty");
    }
    if v.strategy.trim().is_empty() {
        c.err("strategy", "must name the default `.ems` strategy");
    }
    body(&mut c, &v.body);
    for (name, rl) in [("nedc", &v.road_load.nedc), ("wltp", &v.road_load.wltp)] {
        let p = format!("road_load.{name}");
        c.positive(&format!("{p}.test_mass_kg"), rl.test_mass_kg);
        if rl.test_mass_kg.is_finite() && v.body.curb_mass_kg.is_finite() && rl.test_mass_kg < v.body.curb_mass_kg * 0.9
        {
            c.err(
                format!("{p}.test_mass_kg"),
                format!(
                    "test mass {} kg is well below the curb mass {} kg",
                    rl.test_mass_kg, v.body.curb_mass_kg
                ),
            );
        }
        c.non_negative(&format!("{p}.f0_n"), rl.f0_n);
        c.finite(&format!("{p}.f1_n_per_kmh"), rl.f1_n_per_kmh);
        c.non_negative(&format!("{p}.f2_n_per_kmh2"), rl.f2_n_per_kmh2);
    }
    c.range("ambient_temp_c", v.ambient_temp_c, -40.0, 60.0);
    let d = &v.driver;
    for (n, x) in [
        ("tau_s", d.tau_s),
        ("ti_s", d.ti_s),
        ("brake_tau_s", d.brake_tau_s),
        ("brake_ti_s", d.brake_ti_s),
        ("integral_limit_n", d.integral_limit_n),
    ] {
        c.positive(&format!("driver.{n}"), x);
    }
    c.non_negative("driver.reset_speed_kmh", d.reset_speed_kmh);
    c.range("driver.kickdown_pedal", d.kickdown_pedal, 0.01, 1.0);

    topology(&mut c, v);
    if let Some(e) = &v.engine {
        engine(&mut c, e, v);
    }
    if let Some(p0) = &v.p0 {
        c.positive("p0.belt_ratio", p0.belt_ratio);
        motor(&mut c, "p0.machine", &p0.machine);
    }
    if let Some(m) = &v.p2 {
        motor(&mut c, "p2", m);
    }
    for (name, m) in [("p3", &v.p3), ("p4", &v.p4)] {
        if let Some(m) = m {
            geared_machine(&mut c, name, m);
        }
    }
    transmission(&mut c, &v.transmission);
    if let Some(b) = &v.battery {
        battery(&mut c, b);
    }
    electrical(&mut c, v);
    brakes(&mut c, &v.brakes);
    // One message per field: the plausibility range only where the field's
    // own checks passed.
    for i in super::plausible::check(v).0 {
        if !c.out.iter().any(|o| o.path == i.path) {
            c.out.push(i);
        }
    }
    if let Some(g) = &v.generate {
        c.out.extend(super::maps::check_spec(
            g,
            v.engine.as_ref().map(|e| (e.idle_speed_rpm, e.max_speed_rpm)),
            [
                v.p0.as_ref().map(|p| p.machine.max_speed_rpm),
                v.p2.as_ref().map(|m| m.max_speed_rpm),
                v.p3.as_ref().map(|p| p.machine.max_speed_rpm),
                v.p4.as_ref().map(|p| p.machine.max_speed_rpm),
            ],
            v.battery.is_some(),
        ));
    }
    c.out
}

/// A P3 or P4 section: its reduction and its machine.
fn geared_machine(c: &mut Checker, name: &str, m: &GearedMachineSpec) {
    c.positive(&format!("{name}.ratio"), m.ratio);
    let eff = format!("{name}.gear_efficiency");
    if c.finite(&eff, m.gear_efficiency) && !(m.gear_efficiency > 0.0 && m.gear_efficiency <= 1.0) {
        c.err(&eff, "must be > 0 and <= 1");
    }
    motor(c, &format!("{name}.machine"), &m.machine);
}

fn body(c: &mut Checker, b: &BodySpec) {
    c.positive("body.curb_mass_kg", b.curb_mass_kg);
    if b.curb_mass_kg.is_finite() && b.curb_mass_kg > 0.0 && !(100.0..=40_000.0).contains(&b.curb_mass_kg) {
        c.err(
            "body.curb_mass_kg",
            format!("{} kg is not a road vehicle's mass (100..40000 kg)", b.curb_mass_kg),
        );
    }
    c.positive("body.wheel_radius_m", b.wheel_radius_m);
    if b.wheel_radius_m.is_finite() && b.wheel_radius_m > 0.0 && !(0.1..=1.0).contains(&b.wheel_radius_m) {
        c.err(
            "body.wheel_radius_m",
            format!("{} m is not a wheel radius (0.1..1 m)", b.wheel_radius_m),
        );
    }
    c.range("body.rotating_mass_factor", b.rotating_mass_factor, 1.0, 1.5);
    if c.finite("body.driven_axle_load_share", b.driven_axle_load_share)
        && !(b.driven_axle_load_share > 0.0 && b.driven_axle_load_share <= 1.0)
    {
        c.err("body.driven_axle_load_share", "must be > 0 and <= 1");
    }
    c.range("body.tyre_road_friction", b.tyre_road_friction, 0.05, 2.0);
}

fn topology(c: &mut Checker, v: &VehicleSpec) {
    c.out.extend(super::topology::check(v));
    if let Some(g) = &v.planetary {
        for (f, z) in [
            ("planetary.sun_teeth", g.sun_teeth),
            ("planetary.ring_teeth", g.ring_teeth),
        ] {
            if c.finite(f, z) && !((8.0..=300.0).contains(&z) && z.fract() == 0.0) {
                c.err(f, format!("{z} is not a tooth count (a whole number, 8..300)"));
            }
        }
        if g.ring_teeth <= g.sun_teeth {
            c.err("planetary.ring_teeth", "a ring has more teeth than its sun");
        }
    }
    let t = v.topology();
    if t.p0 == Some(super::topology::P0Seat::Sun) {
        if let Some(p0) = &v.p0 {
            if p0.belt_ratio != 1.0 {
                c.err("p0.belt_ratio", "MG1 sits on the sun of a power split: write 1.0");
            }
        }
    }
    if v.p4.is_some() && v.body.drive == Drive::Awd {
        c.err(
            "body.drive",
            "with a `p4` e-axle, `drive` names the axle the gearbox drives (`fwd` or `rwd`); the e-axle drives the other one",
        );
    }
    if let Some(e) = &v.engine {
        match e.start.starter {
            StarterSpec::P0 if v.p0.is_none() => c.err("engine.start.starter", "starter `p0` needs a `p0` machine"),
            StarterSpec::P2 if v.p2.is_none() => c.err("engine.start.starter", "starter `p2` needs a `p2` machine"),
            StarterSpec::P2 if !t.engine_clutch() => c.err(
                "engine.start.starter",
                "starter `p2` needs a clutch from the crank to the gearbox input",
            ),
            _ => {}
        }
    }
    if t.single_speed() && v.transmission.kind != GearboxKindSpec::SingleSpeed && v.transmission.gear_ratios.len() != 1
    {
        c.err(
            "transmission.kind",
            format!(
                "a {} vehicle here drives through a single-speed reduction",
                match t.coupling {
                    super::topology::CouplingSpec::Planetary => "power-split",
                    _ if t.engine => "series",
                    _ => "battery-electric",
                }
            ),
        );
    }
}

fn engine(c: &mut Checker, e: &EngineSpec, v: &VehicleSpec) {
    let p = "engine";
    c.positive("engine.displacement_l", e.displacement_l);
    c.positive("engine.idle_speed_rpm", e.idle_speed_rpm);
    c.positive("engine.free_speed_rate_rpm_per_s", e.free_speed_rate_rpm_per_s);
    c.positive("engine.max_speed_rpm", e.max_speed_rpm);
    if e.max_speed_rpm <= e.idle_speed_rpm {
        c.err(
            "engine.max_speed_rpm",
            format!("must exceed idle_speed_rpm ({})", e.idle_speed_rpm),
        );
    }
    c.torque_curve("engine.full_load", &e.full_load, 1.0);
    c.torque_curve("engine.drag", &e.drag, -1.0);
    for (name, m) in [
        ("fuel_map_hot", Some(&e.fuel_map_hot)),
        ("fuel_map_cold", e.fuel_map_cold.as_ref()),
    ] {
        let Some(m) = m else { continue };
        let base = format!("{p}.{name}");
        if c.map2(
            &base,
            "speed_rpm",
            &m.speed_rpm,
            "torque_nm",
            &m.torque_nm,
            "fuel_gps",
            &m.fuel_gps,
        ) {
            for (i, row) in m.fuel_gps.iter().enumerate() {
                for (j, f) in row.iter().enumerate() {
                    if *f < 0.0 {
                        c.err(
                            format!("{base}.fuel_gps[{i}][{j}]"),
                            format!("fuel rate must be >= 0, is {f}"),
                        );
                    }
                }
            }
            // The map must cover the operating range it is used in.
            if let (Some(t_max), Some(t_top)) = (
                e.full_load.torque_nm.iter().copied().reduce(f64::max),
                m.torque_nm.last(),
            ) {
                if *t_top < 0.95 * t_max {
                    c.err(
                        format!("{base}.torque_nm"),
                        format!("fuel map ends at {t_top} N·m, below the full-load torque {t_max} N·m"),
                    );
                }
            }
        }
    }
    if !(e.cold_map_temp_c < e.hot_map_temp_c) {
        c.err("engine.hot_map_temp_c", "must be above cold_map_temp_c");
    }
    c.positive("engine.start.crank_time_s", e.start.crank_time_s);
    c.positive("engine.start.crank_torque_nm", e.start.crank_torque_nm);
    c.positive("engine.start.crank_speed_rpm", e.start.crank_speed_rpm);
    c.efficiency("engine.start.starter_efficiency", e.start.starter_efficiency);
    let t = &e.thermal;
    let b = "engine.thermal";
    for (n, x) in [
        ("block_heat_capacity_j_per_k", t.block_heat_capacity_j_per_k),
        ("coolant_heat_capacity_j_per_k", t.coolant_heat_capacity_j_per_k),
        ("oil_heat_capacity_j_per_k", t.oil_heat_capacity_j_per_k),
        ("block_coolant_w_per_k", t.block_coolant_w_per_k),
        ("radiator_w_per_k", t.radiator_w_per_k),
    ] {
        c.positive(&format!("{b}.{n}"), x);
    }
    for (n, x) in [
        ("block_coolant_pump_off_w_per_k", t.block_coolant_pump_off_w_per_k),
        ("block_oil_w_per_k", t.block_oil_w_per_k),
        ("block_ambient_w_per_k", t.block_ambient_w_per_k),
        ("oil_ambient_w_per_k", t.oil_ambient_w_per_k),
        ("coolant_ambient_w_per_k", t.coolant_ambient_w_per_k),
    ] {
        c.non_negative(&format!("{b}.{n}"), x);
    }
    if !(t.thermostat_open_c < t.thermostat_full_c) {
        c.err(format!("{b}.thermostat_full_c"), "must be above thermostat_open_c");
    }
    c.range(&format!("{b}.wall_heat_fraction"), t.wall_heat_fraction, 0.0, 1.0);
    if let Some(t0) = e.initial_temp_c {
        c.range("engine.initial_temp_c", t0, -40.0, 120.0);
    }
    let _ = v;
}

fn motor(c: &mut Checker, base: &str, m: &MotorSpec) {
    c.positive(&format!("{base}.max_speed_rpm"), m.max_speed_rpm);
    c.torque_curve(&format!("{base}.peak_torque"), &m.peak_torque, 1.0);
    c.torque_curve(&format!("{base}.cont_torque"), &m.cont_torque, 1.0);
    let pairs = [
        ("cont_torque", &m.cont_torque, "peak_torque", &m.peak_torque),
        (
            "cont_gen_torque",
            m.cont_gen_torque.as_ref().unwrap_or(&m.cont_torque),
            "peak_gen_torque",
            m.peak_gen_torque.as_ref().unwrap_or(&m.peak_torque),
        ),
    ];
    if let Some(g) = &m.peak_gen_torque {
        c.torque_curve(&format!("{base}.peak_gen_torque"), g, 1.0);
    }
    if let Some(g) = &m.cont_gen_torque {
        c.torque_curve(&format!("{base}.cont_gen_torque"), g, 1.0);
    }
    // Limits consistent: continuous never above peak.
    for (cn, cont, pn, peak) in pairs {
        if cont.speed_rpm.len() == cont.torque_nm.len() && peak.speed_rpm.len() == peak.torque_nm.len() {
            for (i, (w, t)) in cont.speed_rpm.iter().zip(&cont.torque_nm).enumerate() {
                let tp = interp(&peak.speed_rpm, &peak.torque_nm, *w);
                if *t > tp * (1.0 + 1e-9) + 1e-9 {
                    c.err(
                        format!("{base}.{cn}.torque_nm[{i}]"),
                        format!("limits inconsistent: continuous torque {t} N·m at {w} rpm exceeds the peak torque {tp:.1} N·m (`{pn}`)"),
                    );
                    break;
                }
            }
        }
    }
    c.positive(&format!("{base}.peak_time_s"), m.peak_time_s);
    c.non_negative(&format!("{base}.recovery_time_s"), m.recovery_time_s);
    let e = &m.efficiency;
    let eb = format!("{base}.efficiency");
    if c.map2(
        &eb,
        "speed_rpm",
        &e.speed_rpm,
        "torque_nm",
        &e.torque_nm,
        "efficiency",
        &e.efficiency,
    ) {
        for (i, row) in e.efficiency.iter().enumerate() {
            for (j, x) in row.iter().enumerate() {
                c.efficiency(&format!("{eb}.efficiency[{i}][{j}]"), *x);
            }
        }
    }
    c.efficiency(&format!("{base}.inverter_efficiency"), m.inverter_efficiency);
    c.torque_curve(&format!("{base}.drag_torque"), &m.drag_torque, 1.0);
}

fn transmission(c: &mut Checker, t: &TransmissionSpec) {
    let b = "transmission";
    if t.gear_ratios.is_empty() {
        c.err("transmission.gear_ratios", "needs at least one gear");
    }
    for (i, r) in t.gear_ratios.iter().enumerate() {
        c.positive(&format!("{b}.gear_ratios[{i}]"), *r);
        if i > 0 && !(*r < t.gear_ratios[i - 1]) {
            c.err(
                format!("{b}.gear_ratios[{i}]"),
                format!(
                    "gear ratios must decrease from first to top gear: {r} follows {}",
                    t.gear_ratios[i - 1]
                ),
            );
        }
    }
    if t.gear_ratios.len() > 30 {
        c.err("transmission.gear_ratios", "more than 30 gears");
    }
    if c.same_len(
        "transmission.gear_efficiency",
        "`gear_efficiency`",
        t.gear_efficiency.len(),
        "gear_ratios",
        t.gear_ratios.len(),
    ) {
        for (i, e) in t.gear_efficiency.iter().enumerate() {
            c.efficiency(&format!("{b}.gear_efficiency[{i}]"), *e);
        }
    }
    if let Some(l) = &t.spin_loss {
        // A drag of more than 50 N·m at the input is a unit slip, not a gearbox.
        c.range("transmission.spin_loss.torque_nm", l.torque_nm, 0.0, 50.0);
        c.range("transmission.spin_loss.per_1000rpm_nm", l.per_1000rpm_nm, 0.0, 50.0);
    }
    c.positive("transmission.final_drive_ratio", t.final_drive_ratio);
    c.efficiency("transmission.final_drive_efficiency", t.final_drive_efficiency);
    c.range("transmission.shift_time_s", t.shift_time_s, 0.0, 5.0);
    c.range("transmission.shift_torque_factor", t.shift_torque_factor, 0.0, 1.0);
    if let Some(l) = t.launch_speed_rpm {
        c.positive("transmission.launch_speed_rpm", l);
    }
    match &t.shift_rule {
        Some(r) => {
            let rb = "transmission.shift_rule";
            let ok = c.curve(rb, "pedal", &r.pedal, "upshift_rpm", &r.upshift_rpm)
                & c.curve(rb, "pedal", &r.pedal, "downshift_rpm", &r.downshift_rpm);
            if ok {
                for (i, (u, d)) in r.upshift_rpm.iter().zip(&r.downshift_rpm).enumerate() {
                    if !(u > d) {
                        c.err(
                            format!("{rb}.upshift_rpm[{i}]"),
                            format!("upshift speed {u} rpm must exceed the downshift speed {d} rpm"),
                        );
                    }
                }
                if r.pedal[0] < 0.0 || r.pedal[r.pedal.len() - 1] > 1.0 {
                    c.err(format!("{rb}.pedal"), "pedal points must lie in [0, 1]");
                }
            }
            c.non_negative(&format!("{rb}.min_time_in_gear_s"), r.min_time_in_gear_s);
        }
        None if t.gear_ratios.len() > 1 => c.err(
            "transmission.shift_rule",
            "a gearbox with several gears needs a shift rule (used where the cycle prescribes no gear)",
        ),
        None => {}
    }
    match (&t.torque_converter, t.kind) {
        (None, GearboxKindSpec::Automatic) => c.err(
            "transmission.torque_converter",
            "an automatic gearbox needs a torque converter",
        ),
        (Some(_), k) if k != GearboxKindSpec::Automatic => c.err(
            "transmission.torque_converter",
            "only an automatic gearbox has a torque converter",
        ),
        (Some(tc), _) => {
            let tb = "transmission.torque_converter";
            let ok = c.curve(
                tb,
                "speed_ratio",
                &tc.speed_ratio,
                "capacity_rpm_per_sqrt_nm",
                &tc.capacity_rpm_per_sqrt_nm,
            ) & c.curve(tb, "speed_ratio", &tc.speed_ratio, "torque_ratio", &tc.torque_ratio);
            if ok {
                if tc.speed_ratio[0] < 0.0 || *tc.speed_ratio.last().unwrap() >= 1.0 {
                    c.err(format!("{tb}.speed_ratio"), "speed ratios must lie in [0, 1)");
                }
                for (i, k) in tc.capacity_rpm_per_sqrt_nm.iter().enumerate() {
                    c.positive(&format!("{tb}.capacity_rpm_per_sqrt_nm[{i}]"), *k);
                    if i > 0 && *k < tc.capacity_rpm_per_sqrt_nm[i - 1] {
                        c.err(
                            format!("{tb}.capacity_rpm_per_sqrt_nm[{i}]"),
                            "capacity factor must not fall with speed ratio",
                        );
                    }
                }
                for (i, (tr, sr)) in tc.torque_ratio.iter().zip(&tc.speed_ratio).enumerate() {
                    if *tr <= 0.0 || tr * sr > 1.0 {
                        c.err(
                            format!("{tb}.torque_ratio[{i}]"),
                            format!(
                                "torque ratio must be > 0 with speed ratio × torque ratio <= 1 (efficiency), is {tr}"
                            ),
                        );
                    }
                }
            }
            if tc.lockup_min_gear == 0 {
                c.err(format!("{tb}.lockup_min_gear"), "gears count from 1");
            }
            c.positive(&format!("{tb}.lockup_speed_rpm"), tc.lockup_speed_rpm);
        }
        _ => {}
    }
}

fn battery(c: &mut Checker, b: &BatterySpec) {
    let p = "battery";
    if b.cells_series == 0 {
        c.err("battery.cells_series", "must be >= 1");
    }
    if b.cells_parallel == 0 {
        c.err("battery.cells_parallel", "must be >= 1");
    }
    c.positive("battery.cell_capacity_ah", b.cell_capacity_ah);
    for (n, m) in [("r_discharge", &b.r_discharge), ("r_charge", &b.r_charge)] {
        let base = format!("{p}.{n}");
        if c.map2(&base, "soc", &m.soc, "temp_c", &m.temp_c, "r_cell_ohm", &m.r_cell_ohm) {
            for (i, row) in m.r_cell_ohm.iter().enumerate() {
                for (j, r) in row.iter().enumerate() {
                    if *r <= 0.0 {
                        c.err(
                            format!("{base}.r_cell_ohm[{i}][{j}]"),
                            format!("resistance must be > 0, is {r}"),
                        );
                    }
                }
            }
        }
    }
    c.efficiency("battery.coulombic_efficiency", b.coulombic_efficiency);
    let l = &b.current_limits;
    let lb = "battery.current_limits";
    for (n, x) in [
        ("discharge_peak_a", l.discharge_peak_a),
        ("discharge_cont_a", l.discharge_cont_a),
        ("charge_peak_a", l.charge_peak_a),
        ("charge_cont_a", l.charge_cont_a),
        ("peak_time_s", l.peak_time_s),
    ] {
        c.positive(&format!("{lb}.{n}"), x);
    }
    c.non_negative(&format!("{lb}.recovery_time_s"), l.recovery_time_s);
    if l.discharge_cont_a > l.discharge_peak_a {
        c.err(
            format!("{lb}.discharge_cont_a"),
            "limits inconsistent: continuous current above the peak current",
        );
    }
    if l.charge_cont_a > l.charge_peak_a {
        c.err(
            format!("{lb}.charge_cont_a"),
            "limits inconsistent: continuous current above the peak current",
        );
    }
    c.positive("battery.cell_voltage_min_v", b.cell_voltage_min_v);
    if !(b.cell_voltage_max_v > b.cell_voltage_min_v) {
        c.err(
            "battery.cell_voltage_max_v",
            "limits inconsistent: must exceed cell_voltage_min_v",
        );
    }
    for (n, x) in [
        ("max_discharge_power_w", b.max_discharge_power_w),
        ("max_charge_power_w", b.max_charge_power_w),
    ] {
        if let Some(x) = x {
            c.positive(&format!("battery.{n}"), x);
        }
    }
    let w = &b.soc_window;
    c.range("battery.soc_window.min", w.min, 0.0, 1.0);
    c.range("battery.soc_window.max", w.max, 0.0, 1.0);
    if !(w.min < w.max) {
        c.err(
            "battery.soc_window.max",
            "limits inconsistent: must exceed soc_window.min",
        );
    }
    if let Some(d) = &b.soc_display {
        if !(d.min < d.max) || !d.min.is_finite() || !d.max.is_finite() {
            c.err("battery.soc_display.max", "must exceed soc_display.min");
        }
    }
    if !(b.soc_initial >= w.min && b.soc_initial <= w.max) {
        c.err(
            "battery.soc_initial",
            format!("{} lies outside soc_window [{}, {}]", b.soc_initial, w.min, w.max),
        );
    }
    // OCV must be finite, and inside the cell voltage limits over the window.
    let o = &b.ocv;
    let params = crate::physics::battery::OcvParams {
        a: o.a,
        b: o.b,
        c: o.c,
        d: o.d,
        m: o.m,
        n: o.n,
    };
    if w.min < w.max && w.min >= 0.0 && w.max <= 1.0 {
        let mut bad = None;
        for k in 0..=50 {
            let s = w.min + (w.max - w.min) * k as f64 / 50.0;
            let u = params.cell_ocv_v(s);
            if !u.is_finite() || u <= 0.0 {
                bad = Some(format!("OCV is {u} V at SOC {s:.3}"));
                break;
            }
            if u < b.cell_voltage_min_v * 0.999 || u > b.cell_voltage_max_v * 1.001 {
                bad = Some(format!(
                    "OCV {u:.3} V at SOC {s:.3} lies outside the cell voltage limits [{}, {}] V",
                    b.cell_voltage_min_v, b.cell_voltage_max_v
                ));
                break;
            }
        }
        if let Some(m) = bad {
            c.err("battery.ocv", m);
        }
    }
    c.positive("battery.thermal.heat_capacity_j_per_k", b.thermal.heat_capacity_j_per_k);
    c.non_negative("battery.thermal.h_w_per_k", b.thermal.h_w_per_k);
}

fn electrical(c: &mut Checker, v: &VehicleSpec) {
    let e = &v.electrical;
    c.non_negative("electrical.aux_load_w", e.aux_load_w);
    c.non_negative("electrical.recharge_power_w", e.recharge_power_w);
    for (n, x) in [("dcdc", &e.dcdc), ("alternator", &e.alternator)] {
        if let Some(x) = x {
            c.efficiency(&format!("electrical.{n}.efficiency"), x.efficiency);
            c.positive(&format!("electrical.{n}.max_power_w"), x.max_power_w);
        }
    }
    if v.battery.is_some() && e.dcdc.is_none() {
        c.err(
            "electrical.dcdc",
            "a vehicle with a traction battery supplies its 12 V net through a DC/DC converter",
        );
    }
    if v.battery.is_none() && e.alternator.is_none() {
        c.err(
            "electrical.alternator",
            "a vehicle without traction battery needs an alternator",
        );
    }
}

fn brakes(c: &mut Checker, b: &BrakesSpec) {
    let r = &b.regen_share;
    if c.map2(
        "brakes.regen_share",
        "decel_mps2",
        &r.decel_mps2,
        "speed_kmh",
        &r.speed_kmh,
        "share",
        &r.share,
    ) {
        for (i, row) in r.share.iter().enumerate() {
            for (j, x) in row.iter().enumerate() {
                c.range(&format!("brakes.regen_share.share[{i}][{j}]"), *x, 0.0, 1.0);
            }
        }
    }
    let (base, xn, x, f) = match &b.regen_window {
        RegenWindowSpec::VehicleSpeed(w) => ("brakes.regen_window", "speed_kmh", &w.speed_kmh, &w.factor),
        RegenWindowSpec::MotorSpeed(w) => ("brakes.regen_window", "speed_rpm", &w.speed_rpm, &w.factor),
    };
    if c.curve(base, xn, x, "factor", f) {
        for (i, v) in f.iter().enumerate() {
            c.range(&format!("{base}.factor[{i}]"), *v, 0.0, 1.0);
        }
    }
    c.positive("brakes.max_decel_mps2", b.max_decel_mps2);
}
