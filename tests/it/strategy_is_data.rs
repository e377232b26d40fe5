//! The architecture is data: editing a strategy file (written to a temporary
//! directory, read back and compiled at run time) changes the behaviour of
//! the same plant without recompiling emsc. One case per bundled strategy.

use crate::common::vehicles::{run_vm, vehicle_and_strategy, RunOpts};
use emsc::diag::SourceFile;
use emsc::sim::trace::col;

/// Write the vehicle's strategy with `from` replaced by `to` to a temp file and read it back.
fn edited(stem: &str, from: &str, to: &str) -> SourceFile {
    let (_, src) = vehicle_and_strategy(stem);
    assert!(src.text.contains(from), "{stem}: `{from}` not found in the strategy");
    let dir = std::env::temp_dir().join(format!("emsc-strategy-is-data-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(format!("{stem}_edited.ems"));
    std::fs::write(&path, src.text.replace(from, to)).unwrap();
    SourceFile::new(path.display().to_string(), std::fs::read_to_string(&path).unwrap())
}

fn wltc() -> emsc::cycle::Cycle {
    emsc::cycle::bundled("wltc3b").unwrap()
}

fn engine_on_steps(r: &emsc::sim::SimResult) -> usize {
    r.trace.column(col::ENGINE_ON).iter().filter(|x| **x > 0.5).count()
}

#[test]
fn v3_lower_ev_power_threshold_starts_the_engine_in_charge_depleting() {
    let o = RunOpts {
        soc0: Some(0.9),
        ..Default::default()
    };
    let base = run_vm("v3_p2_phev", None, &wltc(), &o);
    let src = edited(
        "v3_p2_phev",
        "param p_ev_max_cd  : kW   = 72 kW;",
        "param p_ev_max_cd  : kW   = 25 kW;",
    );
    let alt = run_vm("v3_p2_phev", Some(&src), &wltc(), &o);
    println!(
        "V3 CD WLTC engine-on steps: {} → {}",
        engine_on_steps(&base),
        engine_on_steps(&alt)
    );
    assert_eq!(engine_on_steps(&base), 0);
    assert!(engine_on_steps(&alt) > 100 && alt.summary.co2_g_per_km > 5.0);
}

#[test]
fn v2_higher_ev_only_speed_keeps_the_engine_off_longer() {
    let o = RunOpts {
        soc0: Some(0.1075),
        ..Default::default()
    };
    let base = run_vm("v2_p0p2_phev", None, &wltc(), &o);
    let src = edited(
        "v2_p0p2_phev",
        "param v_ev_only    : km/h = 25 km/h;",
        "param v_ev_only    : km/h = 60 km/h;",
    );
    let alt = run_vm("v2_p0p2_phev", Some(&src), &wltc(), &o);
    let below = |r: &emsc::sim::SimResult| {
        let (on, v) = (r.trace.column(col::ENGINE_ON), r.trace.column(col::SPEED_KMH));
        (0..on.len()).filter(|&k| on[k] > 0.5 && v[k] < 55.0).count()
    };
    println!(
        "V2 CS WLTC engine on below 55 km/h: {} → {} steps",
        below(&base),
        below(&alt)
    );
    // Both follow the cycle: at this SOC the engine must still start when the
    // strategy asks (until the crank could draw on the reserve below the
    // window, the 60 km/h run stalled at the floor after 4 km and "passed"
    // with no engine at all).
    for r in [&base, &alt] {
        let s = &r.summary;
        assert!((s.distance_km / s.target_distance_km - 1.0).abs() < 0.02, "{s:?}");
    }
    assert!(below(&base) > 0 && (below(&alt) as f64) < 0.75 * below(&base) as f64);
}

#[test]
fn v1_higher_regen_cutoff_speed_moves_regen_up() {
    let o = RunOpts {
        soc0: Some(0.4),
        ..Default::default()
    };
    let src = edited(
        "v1_p0_mhev",
        "param v_regen_min    : km/h = 10 km/h;",
        "param v_regen_min    : km/h = 40 km/h;",
    );
    let base = run_vm("v1_p0_mhev", None, &wltc(), &o);
    let alt = run_vm("v1_p0_mhev", Some(&src), &wltc(), &o);
    let regen_below_40 = |r: &emsc::sim::SimResult| {
        let (v, req, p0) = (
            r.trace.column(col::SPEED_KMH),
            r.trace.column(col::WHEEL_TORQUE_REQ_NM),
            r.trace.column(col::P0_TORQUE_NM),
        );
        (0..v.len())
            .filter(|&k| v[k] < 39.0 && req[k] < 0.0 && p0[k] < -0.5)
            .count()
    };
    println!(
        "V1 regen steps below 39 km/h: {} → {}",
        regen_below_40(&base),
        regen_below_40(&alt)
    );
    assert!(regen_below_40(&base) > 0 && regen_below_40(&alt) == 0);
}

#[test]
fn bev_regen_torque_limit_cuts_recovered_energy() {
    let o = RunOpts::default();
    let src = edited(
        "bev_compact",
        "output p2_trq : Nm   = if i_total > 0.5 then trq_whl_req / i_total else 0 Nm;",
        "output p2_trq : Nm   = max(if i_total > 0.5 then trq_whl_req / i_total else 0 Nm, -20 Nm);",
    );
    let base = run_vm("bev_compact", None, &wltc(), &o);
    let alt = run_vm("bev_compact", Some(&src), &wltc(), &o);
    println!(
        "BEV WLTC: {:.2} → {:.2} kWh/100 km",
        base.summary.elec_kwh_per_100km, alt.summary.elec_kwh_per_100km
    );
    assert!(alt.summary.elec_kwh_per_100km > base.summary.elec_kwh_per_100km * 1.05);
}

#[test]
fn conventional_start_stop_saves_idle_fuel() {
    let o = RunOpts::default();
    let src = edited(
        "conv_gasoline",
        "output eng_on   : bool = true;",
        "output eng_on   : bool = !held(v_veh < 0.5 km/h && trq_whl_req < 100 Nm, 1 s);",
    );
    let base = run_vm("conv_gasoline", None, &wltc(), &o);
    let alt = run_vm("conv_gasoline", Some(&src), &wltc(), &o);
    println!(
        "conventional WLTC: {:.1} → {:.1} g CO2/km, starts {} → {}",
        base.summary.co2_g_per_km, alt.summary.co2_g_per_km, base.summary.engine_starts, alt.summary.engine_starts
    );
    assert!(
        alt.summary.co2_g_per_km < base.summary.co2_g_per_km - 2.0
            && alt.summary.engine_starts > base.summary.engine_starts
    );
}
