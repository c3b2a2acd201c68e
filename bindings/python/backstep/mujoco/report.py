"""MuJoCo beside the planar plant: the runs, their tables and figures.

Two users:

- ``make demo``: compare.run_comparison calls :func:`demo_section` (when MuJoCo
  is installed) for the closed-loop table of the comparison's scenarios x
  controllers x gain sets and an overlay figure per scenario;
  report.render_report adds :func:`render_section`'s lines.
- ``make mujoco-report`` (``python -m backstep.mujoco.report --out out/mujoco``):
  every figure of docs/results/mujoco.md: open-loop agreement by timestep,
  the closed-loop table, a floor-friction sweep, payloads that move the centre
  of mass, and the hand-written robot of config/robots/.
"""

from __future__ import annotations

import argparse
import json
import math
import multiprocessing
import os
import time
from concurrent.futures import ProcessPoolExecutor
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple

import numpy as np

__all__ = ["engine_run", "closed_loop_runs", "demo_section", "render_section", "open_loop_study", "main",
           "physical_limits", "pitch_words", "OPEN_LOOP_TIMESTEPS", "FRICTIONS", "PAYLOADS"]

#: Engine timesteps of the open-loop study [s].
OPEN_LOOP_TIMESTEPS = (2e-3, 1e-3, 5e-4, 2.5e-4, 1e-4)
#: Floor friction coefficients of the sweep.
FRICTIONS = (1.0, 0.7, 0.5, 0.3, 0.2, 0.1)
#: Payloads: name -> (mass [kg], offset from A [forward, left, up] [m]).
PAYLOADS = {
    "none": (0.0, (0.0, 0.0, 0.0)),
    "4 kg high ahead": (4.0, (0.10, 0.0, 0.30)),
    "4 kg behind": (4.0, (-0.15, 0.0, 0.10)),
    "8 kg behind (COM behind the axle)": (8.0, (-0.20, 0.0, 0.10)),
    "4 kg to the left": (4.0, (0.05, 0.15, 0.10)),
}
OFF_CASTER = 1e-6  # [N] a support load below this is "off the floor"
SOFT_CONTACT = 0.02  # [s] MuJoCo's default contact time constant (the generated model's is 2 timesteps)


def open_loop_torque(t: float) -> Tuple[float, float]:
    """The open-loop study's wheel torques [N m]: two sines with a bias, a turning and
    speeding robot (|v| up to about 0.6 m/s, |omega| up to 2 rad/s in 4 s), below the
    tipping and traction limits of the default robot."""
    return (0.9 * math.sin(2 * math.pi * 0.5 * t) + 0.25, 0.9 * math.sin(2 * math.pi * 0.3 * t + 0.5) + 0.25)


def _engine_metrics(r: Any) -> Dict[str, Any]:
    log = r.log
    slips = np.concatenate([log["slip_r"], log["slip_l"]])
    loads = np.concatenate([log["normal_r"], log["normal_l"]])
    return {
        "iae": r.metrics["position_iae_m_s"],
        "steady_rms": r.metrics["position_steady_state_rms_m"],
        "max_slip": float(np.max(slips)),
        "airborne_wheel_fraction": float(np.mean(loads <= 0.0)),
        "pitch_min_deg": math.degrees(float(np.min(log["pitch"]))),
        "pitch_max_deg": math.degrees(float(np.max(log["pitch"]))),
        "roll_max_deg": math.degrees(float(np.max(np.abs(log["roll"])))),
        "off_caster_fraction": float(np.mean(log["normal_other"] < OFF_CASTER)),
        "torque_max": r.metrics["torque_max_n_m"],
    }


def engine_run(args: Tuple[str, str, Sequence[str], Dict[str, Any]]) -> Dict[str, Any]:
    """One scenario x controller x overrides on MuJoCo and on the plant (a process-pool job).
    args: (scenario path, controller, overrides, extra keyword arguments of simulate)."""
    from .. import simulate as plant_simulate
    from .loop import EngineError, simulate

    path, controller, overrides, kw = args
    plant = plant_simulate(path, controller, list(overrides))
    out = {"scenario": plant.scenario, "path": path, "controller": controller, "overrides": list(overrides),
           "iae_plant": plant.metrics["position_iae_m_s"], "status": "ok"}
    t0 = time.perf_counter()
    try:
        r = simulate(path, controller, list(overrides), **kw)
        out.update(_engine_metrics(r))
        out["relative"] = (out["iae"] - out["iae_plant"]) / out["iae_plant"]
    except EngineError as e:  # the engine run ended early (diverged, tumbled, ...): reported, not hidden
        out["status"], out["detail"], out["cause"], out["diverged_at"] = "diverged", str(e), e.cause, e.t
    out["seconds"] = time.perf_counter() - t0
    return out


def _pool_map(fn: Callable, work: List[Any], jobs: int) -> List[Any]:
    if jobs > 1 and len(work) > 1:
        ctx = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(max_workers=min(jobs, len(work)), mp_context=ctx) as pool:
            return list(pool.map(fn, work))
    return [fn(w) for w in work]


def closed_loop_runs(config_path: str, jobs: int = 2, extra_overrides: Sequence[str] = ()) -> List[Dict[str, Any]]:
    """Every scenario x gain set x controller of a comparison config, on MuJoCo and the plant."""
    from ..compare import load_comparison

    cfg = load_comparison(config_path, list(extra_overrides))
    work = []
    for sc in cfg.scenarios:
        for gs, ov in cfg.gain_sets.items():
            for c in cfg.controllers:
                work.append((sc.path, c, cfg.overrides + ov, {}))
    gain_set_of = {tuple(cfg.overrides + ov): gs for gs, ov in cfg.gain_sets.items()}
    runs = _pool_map(engine_run, work, jobs)
    for r in runs:
        r["gain_set"] = gain_set_of[tuple(r["overrides"])]
    return runs


def traction_torque(path: str, overrides: Sequence[str] = ()) -> float:
    """mu N R [N m]: the largest wheel torque the lighter-loaded wheel of the scenario's robot
    transmits at rest without skidding (static loads of model.static_normal_forces)."""
    from .. import _core
    from .model import static_normal_forces

    cfg = _core.load_scenario(path, list(overrides))
    mj = cfg.mujoco
    n_r, n_l, _ = static_normal_forces(cfg.plant.robot, None, mj.payload_mass, list(mj.payload_offset))
    return float(mj.floor_friction * min(n_r, n_l) * cfg.plant.robot.wheel_radius)


def below_traction(runs: Sequence[Dict[str, Any]], jobs: int) -> List[Dict[str, Any]]:
    """The runs that missed 2 % (or diverged) again, with controller.wheel_pd.torque_max at three
    quarters of the traction torque (a wheel's load moves by about that much in a turn)."""
    redo = [r for r in runs if r["status"] != "ok" or abs(r["relative"]) > 0.02]
    work = []
    for r in redo:
        limit = round(0.75 * float(traction_torque(r["path"], r["overrides"])), 2)
        work.append((r["path"], r["controller"], r["overrides"] + [f"controller.wheel_pd.torque_max={limit!r}"], {}))
    again = _pool_map(engine_run, work, jobs)
    for r, old in zip(again, redo):
        r["gain_set"] = old["gain_set"]
        r["torque_limit"] = float(r["overrides"][-1].split("=")[1])
    return again


def _overlay(path: str, controller: str, overrides: Sequence[str], out_png: str, **kw) -> None:
    from .. import simulate as plant_simulate
    from .figures import DPI, overlay_figure
    from .loop import simulate

    r = simulate(path, controller, list(overrides), **kw)
    p = plant_simulate(path, controller, list(overrides))
    overlay_figure(r, p).savefig(out_png, dpi=DPI)


def demo_section(config: Any, out_dir: str, jobs: int = 2, echo: Callable[[str], None] = print) -> Dict[str, Any]:
    """The closed-loop runs of a comparison (compare.ComparisonConfig) on MuJoCo, and an overlay
    figure per scenario (first controller, first gain set), under out_dir/mujoco/."""
    from .loop import engine_name

    t0 = time.perf_counter()
    os.makedirs(os.path.join(out_dir, "mujoco"), exist_ok=True)
    controllers = config.controllers
    work = [(sc.path, c, config.overrides + ov, {}) for sc in config.scenarios
            for ov in config.gain_sets.values() for c in controllers]
    gain_set_of = {tuple(config.overrides + ov): gs for gs, ov in config.gain_sets.items()}
    runs = _pool_map(engine_run, work, jobs)
    for r in runs:
        r["gain_set"] = gain_set_of[tuple(r["overrides"])]
    limited = below_traction(runs, jobs)
    figures = {}
    first_gs, first_ov = next(iter(config.gain_sets.items()))
    for sc in config.scenarios:
        stem = os.path.splitext(os.path.basename(sc.path))[0]
        png = os.path.join("mujoco", f"overlay_{stem}.png")
        ov = config.overrides + first_ov
        try:
            _overlay(sc.path, controllers[0], ov, os.path.join(out_dir, png))
            figures[stem] = png
        except RuntimeError:  # diverged (the table says so): drawn again below the traction limit
            limit = round(0.75 * traction_torque(sc.path, ov), 2)
            try:
                _overlay(sc.path, controllers[0], ov + [f"controller.wheel_pd.torque_max={limit!r}"],
                         os.path.join(out_dir, png))
                figures[f"{stem} with |τ| ≤ {limit:g} N m"] = png
            except RuntimeError:
                pass
    seconds = time.perf_counter() - t0
    echo(f"  mujoco: {len(runs)} runs on {engine_name()} beside the plant  {seconds:5.1f} s")
    return {"engine": engine_name(), "runs": runs, "limited": limited, "figures": figures,
            "controller": controllers[0], "gain_set": first_gs, "seconds": seconds}


def _fmt(v: Optional[float], spec: str = ".4g") -> str:
    return "—" if v is None or (isinstance(v, float) and not math.isfinite(v)) else format(v, spec)


def _ended(r: Dict[str, Any]) -> str:
    """How an engine run that did not finish ended: its EngineError's cause and time."""
    return f"{r.get('cause', 'diverged')} at {_fmt(r.get('diverged_at'), '.4g')} s"


def closed_loop_table(runs: Sequence[Dict[str, Any]]) -> List[str]:
    lines = ["| scenario | gain set | controller | IAE plant [m s] | IAE MuJoCo [m s] | difference | max slip [m/s] "
             "| pitch min / max [deg] | time off the caster |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in runs:
        if r["status"] != "ok":
            lines.append(f"| {r['scenario']} | {r['gain_set']} | {r['controller']} | {_fmt(r['iae_plant'])} | "
                         f"{_ended(r)} | — | — | — | — |")
            continue
        lines.append(f"| {r['scenario']} | {r['gain_set']} | {r['controller']} | {_fmt(r['iae_plant'])} | "
                     f"{_fmt(r['iae'])} | {100 * r['relative']:+.2f} % | {_fmt(r['max_slip'], '.2g')} | "
                     f"{r['pitch_min_deg']:.2f} / {r['pitch_max_deg']:.2f} | {100 * r['off_caster_fraction']:.1f} % |")
    return lines


def agreement_words(runs: Sequence[Dict[str, Any]]) -> List[str]:
    ok = [r for r in runs if r["status"] == "ok"]
    within = [r for r in ok if abs(r["relative"]) <= 0.02]
    out = [f"{len(within)} of {len(runs)} runs are within 2 % of the plant's position IAE "
           f"(largest difference {max((abs(r['relative']) for r in ok), default=float('nan')) * 100:.2f} % "
           f"among the runs that finished)."]
    bad = [r for r in runs if r["status"] != "ok" or abs(r.get("relative", 0)) > 0.02]
    for r in bad:
        why = (f"{100 * r['relative']:+.1f} %" if r["status"] == "ok" else
               f"the engine run ended: {_ended(r)}")
        extra = "" if r["status"] != "ok" else (f"; max slip {_fmt(r['max_slip'], '.2g')} m/s, "
                                                f"max |torque| {_fmt(r['torque_max'], '.3g')} N m")
        out.append(f"- `{r['scenario']}` / `{r['gain_set']}` / `{r['controller']}`: {why}{extra}")
    return out


def pitch_words(free: Sequence[Dict[str, Any]], limited: Sequence[Dict[str, Any]]) -> List[str]:
    """The largest nose-up pitch and caster-off time of two sets of the same runs, by controller, over the
    runs that are within 2 % of the plant in both (a skidding run's tumble says nothing of the caster)."""
    def key(r: Dict[str, Any]) -> Tuple[str, str, str]:
        return r["scenario"], r["gain_set"], r["controller"]

    def good(r: Dict[str, Any]) -> bool:
        return r["status"] == "ok" and abs(r["relative"]) <= 0.02

    both = {key(r) for r in free if good(r)} & {key(r) for r in limited if good(r)}
    out = [f"Over the {len(both)} runs within 2 % of the plant with and without the limits:", "",
           "| controller | nose-up pitch, no limits [deg] | with physical limits [deg] | off the caster, no limits "
           "| with physical limits |", "|---|---|---|---|---|"]
    for c in dict.fromkeys(r["controller"] for r in free):
        a = [r for r in free if r["controller"] == c and key(r) in both]
        b = [r for r in limited if r["controller"] == c and key(r) in both]
        if not a or not b:
            continue
        out.append(f"| {c} | {max(-r['pitch_min_deg'] for r in a):.3f} | {max(-r['pitch_min_deg'] for r in b):.3f} | "
                   f"{100 * max(r['off_caster_fraction'] for r in a):.1f} % | "
                   f"{100 * max(r['off_caster_fraction'] for r in b):.1f} % |")
    return out


def render_section(summary: Dict[str, Any]) -> List[str]:
    """report.md lines for summary['mujoco'] (empty when there is none)."""
    mj = summary.get("mujoco")
    if not mj:
        return []
    lines = ["## The same runs on MuJoCo", "",
             f"Every run above again with the plant replaced by a solid robot in {mj['engine']} "
             f"(backstep.mujoco: the MJCF generated from each scenario's plant, contacts, a caster, floor "
             f"friction 1, engine step 1 ms; {mj['seconds']:.0f} s). Position IAE on both, their difference, "
             f"and what only the engine sees: the largest wheel slip, the chassis pitch (negative: nose up) and the "
             f"share of the run the caster is off the floor.", ""]
    lines += agreement_words(mj["runs"])
    lines.append("")
    for name, png in mj["figures"].items():
        lines.append(f"![{name}: MuJoCo and the planar plant, {mj['controller']}, gain set {mj['gain_set']}]({png})")
        lines.append("")
    lines += closed_loop_table(mj["runs"])
    lines.append("")
    lines += limited_section(mj.get("limited") or [])
    return lines


def limited_section(limited: Sequence[Dict[str, Any]]) -> List[str]:
    if not limited:
        return []
    lines = ["Those runs again with the wheel torque limited below the wheels' traction "
             f"(`controller.wheel_pd.torque_max` = {limited[0]['torque_limit']:g} N m, three quarters of μ N R at "
             "rest): the controllers command more torque than the floor can take, so the wheels skid, and a "
             "skidding wheel chatters on its contact in MuJoCo (it leaves the floor for steps at a time while "
             "the controller, which sees the body's velocity and not the wheel's, keeps its torque on). Below "
             "the traction limit:", ""]
    lines += agreement_words(limited)
    lines += [""] + closed_loop_table(limited) + [""]
    return lines


# ------------------------------------------------------------------ make mujoco-report
def open_loop_study(scenario: str, timesteps: Sequence[float] = OPEN_LOOP_TIMESTEPS,
                    duration: float = 4.0) -> List[Dict[str, float]]:
    from .loop import open_loop

    rows = []
    for dt in timesteps:
        ol = open_loop(scenario, open_loop_torque, timestep=dt, overrides={"duration": duration})
        rows.append({"timestep": dt, "v_error": ol.v_error, "omega_error": ol.omega_error,
                     "v_max": float(np.max(np.abs(ol.plant[:, 3]))), "omega_max": float(np.max(np.abs(ol.plant[:, 4])))})
    return rows


def sliding_hop(time_constant: float, timestep: float = 1e-3, radius: float = 0.095, spin: float = 50.0,
                friction: float = 1.0) -> float:
    """How high [m] MuJoCo lets a ball (a lone tyre, 1 kg) rise off the floor in the 0.3 s after it
    is set spinning at `spin` [rad/s] on it, skidding: the height a skidding wheel's contact gains
    from the engine's contact model (a real ball stays on the floor)."""
    import mujoco

    xml = f"""<mujoco><option timestep="{timestep!r}" cone="elliptic"/><worldbody>
      <geom type="plane" size="0 0 1" friction="{friction!r} 0 0" solref="{time_constant!r} 1"/>
      <body pos="0 0 {radius!r}"><freejoint/><geom type="sphere" size="{radius!r}" mass="1"
        solref="{time_constant!r} 1"/></body></worldbody></mujoco>"""
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    mujoco.mj_step(m, d, nstep=int(round(0.3 / timestep)))
    d.qvel[4] = -spin
    top = 0.0
    for _ in range(int(round(0.3 / timestep))):
        mujoco.mj_step(m, d)
        top = max(top, float(d.qpos[2]) - radius)
    return top


def _sweep(path: str, controllers: Sequence[str], settings: Dict[str, List[str]], jobs: int,
           kw: Optional[Dict[str, Any]] = None) -> List[Dict[str, Any]]:
    work = [(path, c, ov, kw or {}) for ov in settings.values() for c in controllers]
    runs = _pool_map(engine_run, work, jobs)
    label = {tuple(ov): name for name, ov in settings.items()}
    for r in runs:
        r["setting"] = label[tuple(r["overrides"])]
    return runs


def physical_limits(mu: float) -> List[str]:
    """Overrides: controller.limits.physical (the summed torque and dv_c/dt clipped to what keeps the caster
    and the wheels on the floor and the wheels from slipping, for the controller's nominal robot) with the
    floor's friction coefficient mu as the controller's robot.friction_coefficient."""
    return ["controller.limits.physical=true", f"robot.friction_coefficient={mu!r}"]


def _limited(path: str, settings: Dict[str, List[str]]) -> Dict[str, List[str]]:
    """Each setting with controller.wheel_pd.torque_max at three quarters of its traction torque."""
    out = {}
    for name, ov in settings.items():
        limit = round(0.75 * traction_torque(path, ov), 2)
        out[f"{name}, |τ| ≤ {limit:g} N m"] = ov + [f"controller.wheel_pd.torque_max={limit!r}"]
    return out


def _sweep_table(runs: Sequence[Dict[str, Any]], what: str) -> List[str]:
    lines = [f"| {what} | controller | IAE plant [m s] | IAE MuJoCo [m s] | steady RMS [m] | converged | max slip "
             "[m/s] | pitch min / max [deg] | max \\|roll\\| [deg] | off the caster |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in runs:
        if r["status"] != "ok":
            lines.append(f"| {r['setting']} | {r['controller']} | {_fmt(r['iae_plant'])} | {_ended(r)} | — | no | — | — "
                         f"| — | — |")
            continue
        conv = "yes" if r["steady_rms"] is not None and r["steady_rms"] < 0.05 else "no"
        lines.append(f"| {r['setting']} | {r['controller']} | {_fmt(r['iae_plant'])} | {_fmt(r['iae'])} | "
                     f"{_fmt(r['steady_rms'], '.3g')} | {conv} | {_fmt(r['max_slip'], '.2g')} | "
                     f"{r['pitch_min_deg']:.1f} / {r['pitch_max_deg']:.1f} | {r['roll_max_deg']:.1f} | "
                     f"{100 * r['off_caster_fraction']:.1f} % |")
    return lines


def main(argv: Optional[Sequence[str]] = None) -> int:
    from .. import _core
    from ..figures import DPI
    from . import figures as mjfig
    from .loop import engine_name, simulate
    from .model import static_normal_forces

    p = argparse.ArgumentParser(prog="python -m backstep.mujoco.report",
                                description="The MuJoCo figures of docs/results/mujoco.md: open loop, closed loop, friction, payload.")
    p.add_argument("--out", required=True, metavar="DIR")
    p.add_argument("--config", default="config/paper.yaml")
    p.add_argument("--jobs", type=int, default=2)
    args = p.parse_args(argv)
    out = args.out
    os.makedirs(out, exist_ok=True)
    t0 = time.perf_counter()
    circular = os.path.join(os.path.dirname(args.config), "scenarios", "circular.yaml")
    mismatch = os.path.join(os.path.dirname(args.config), "scenarios", "circular_mismatch.yaml")
    result: Dict[str, Any] = {"engine": engine_name()}

    print("open loop ...", flush=True)
    result["open_loop"] = {"circular": open_loop_study(circular), "circular_mismatch": open_loop_study(mismatch)}
    ol = result["open_loop"]["circular"]
    mjfig.convergence_figure([r["timestep"] for r in ol], [r["v_error"] for r in ol],
                             [r["omega_error"] for r in ol]).savefig(os.path.join(out, "open_loop.png"), dpi=DPI)

    print("closed loop ...", flush=True)
    result["closed_loop"] = closed_loop_runs(args.config, args.jobs)
    result["closed_loop_limited"] = below_traction(result["closed_loop"], args.jobs)
    result["closed_loop_physical"] = closed_loop_runs(args.config, args.jobs, physical_limits(1.0))

    controllers = list(_core.controller_types())
    print("friction sweep ...", flush=True)
    frictions = {f"μ = {mu:g}": [f"mujoco.floor_friction={mu!r}"] for mu in FRICTIONS}
    result["friction"] = _sweep(circular, controllers, frictions, args.jobs)
    result["friction_soft"] = _sweep(circular, controllers, frictions, args.jobs,
                                     {"contact_time_constant": SOFT_CONTACT})
    result["hop"] = {str(tc): sliding_hop(tc) for tc in (2e-3, SOFT_CONTACT)}
    result["friction_limited"] = _sweep(circular, controllers, _limited(circular, frictions), args.jobs)
    physical = {f"{name}, physical limits": ov + physical_limits(mu) for (name, ov), mu in zip(frictions.items(), FRICTIONS)}
    result["friction_physical"] = _sweep(circular, controllers, physical, args.jobs)
    result["friction_physical_limited"] = _sweep(circular, controllers, _limited(circular, physical), args.jobs)
    for mu in reversed(FRICTIONS):  # the slipperiest floor the fixed controller's run survives
        try:
            worst = simulate(circular, "fixed", {"mujoco.floor_friction": mu})
        except RuntimeError:
            continue
        mjfig.engine_figure(worst, f"circular, fixed, μ = {mu:g}").savefig(os.path.join(out, "friction_lowest.png"),
                                                                          dpi=DPI)
        result["friction_figure_mu"] = mu
        break

    print("payload ...", flush=True)
    payloads = {name: [f"mujoco.payload.mass={m!r}", f"mujoco.payload.offset=[{o[0]!r}, {o[1]!r}, {o[2]!r}]"]
                for name, (m, o) in PAYLOADS.items()}
    result["payload"] = _sweep(circular, controllers, payloads, args.jobs)
    result["payload_limited"] = _sweep(circular, controllers, _limited(circular, payloads), args.jobs)
    physical = {f"{name}, physical limits": ov + physical_limits(1.0) for name, ov in payloads.items()}
    result["payload_physical"] = _sweep(circular, controllers, physical, args.jobs)
    robot = _core.load_scenario(circular).plant.robot
    result["payload_static"] = {name: static_normal_forces(robot, None, m, o) for name, (m, o) in PAYLOADS.items()}

    print("hand-written robot ...", flush=True)
    user = os.path.join(os.path.dirname(args.config), "robots", "small_wheels.xml")
    user_scenario = os.path.join(os.path.dirname(args.config), "robots", "small_wheels.yaml")
    names = {"model": user, "right_wheel": "drive_R", "left_wheel": "drive_L", "base": "base_link"}
    result["user_robot"] = _pool_map(engine_run, [(user_scenario, c, [], names) for c in controllers], args.jobs)
    ur = simulate(user_scenario, "fixed", **names)
    mjfig.engine_figure(ur, "small_wheels.xml (hand-written), circular, fixed").savefig(
        os.path.join(out, "user_robot.png"), dpi=DPI)
    result["seconds"] = time.perf_counter() - t0

    with open(os.path.join(out, "mujoco.json"), "w", encoding="utf-8") as f:
        json.dump(result, f, indent=2, default=float)
        f.write("\n")
    with open(os.path.join(out, "report.md"), "w", encoding="utf-8") as f:
        f.write("\n".join(render_full(result)) + "\n")
    print(f"mujoco report: {os.path.join(out, 'report.md')} ({result['seconds']:.0f} s)")
    return 0


def render_full(result: Dict[str, Any]) -> List[str]:
    L = [f"# The controllers against MuJoCo ({result['engine']})", "",
         "Generated by `make mujoco-report` (`python -m backstep.mujoco.report --out out/mujoco`).", "",
         "## Open loop: the generated model against the planar plant", "",
         "The same wheel torques (two biased sines, `report.open_loop_torque`) held over each 10 ms period, 4 s, "
         "on the generated model and on backstep.Plant; max |difference| / max |plant| of v and ω.", "",
         "| scenario | engine timestep [s] | v | ω | max \\|v\\| [m/s] | max \\|ω\\| [rad/s] |", "|---|---|---|---|---|---|"]
    for sc, rows in result["open_loop"].items():
        for r in rows:
            L.append(f"| {sc} | {r['timestep']:g} | {r['v_error']:.2e} | {r['omega_error']:.2e} | {r['v_max']:.3g} | "
                     f"{r['omega_max']:.3g} |")
    L += ["", "![open loop](open_loop.png)", "", "## Closed loop: the comparison on MuJoCo", ""]
    L += agreement_words(result["closed_loop"]) + [""] + closed_loop_table(result["closed_loop"]) + [""]
    L += limited_section(result["closed_loop_limited"])
    L += ["The same 50 runs with `controller.limits.physical: true` (`robot.friction_coefficient` 1, the floor's): "
          "the summed torque stays below the one that lifts the caster.", ""]
    L += pitch_words(result["closed_loop"], result["closed_loop_physical"])
    L += [""] + agreement_words(result["closed_loop_physical"]) + [""]
    L += closed_loop_table(result["closed_loop_physical"]) + [""]
    L += ["", "## Floor friction (circular, paper gains)", "",
          "The controllers assume no slip; the floor's μ goes from 1 to 0.1. Converged: steady-state RMS "
          "position error below 0.05 m.", ""]
    L += _sweep_table(result["friction"], "floor") + ["", f"![circular, fixed, μ = {result.get('friction_figure_mu')}]"
                                                         "(friction_lowest.png)", ""]
    hop = result["hop"]
    L += [f"Where a wheel skids, the engine itself stops being a model of the floor: a lone ball of the tyre's "
          f"radius set spinning at 50 rad/s on a floor of μ = 1 rises {1000 * hop['0.002']:.1f} mm off it with the "
          f"generated model's stiff contacts (time constant 2 ms) and {1000 * hop[str(SOFT_CONTACT)]:.1f} mm with "
          f"MuJoCo's default 20 ms (`report.sliding_hop`). The same sweep with the softer contacts:", ""]
    L += _sweep_table(result["friction_soft"], "floor (20 ms contacts)") + [""]
    L += ["With the wheel torque limited below the floor's traction (`controller.wheel_pd.torque_max` = 0.75 μ N R), "
          "stiff contacts:", ""]
    L += _sweep_table(result["friction_limited"], "floor, torque limit") + [""]
    L += ["With `controller.limits.physical: true` and `robot.friction_coefficient` = the floor's μ (the "
          "controller's traction and tipping limits: they bound the summed wheel torque, so the forward push, not "
          "the difference of the two that turns the robot):", ""]
    L += _sweep_table(result["friction_physical"], "floor, physical limits") + [""]
    L += ["With both, the physical limits and the per-wheel torque below the traction:", ""]
    L += _sweep_table(result["friction_physical_limited"], "floor, both") + [""]
    L += ["## A payload that moves the centre of mass (circular, paper gains)", "",
          "Static loads from the rigid-body moment balance (model.static_normal_forces), N right / left / caster:", ""]
    for name, (nr, nl, nc) in result["payload_static"].items():
        L.append(f"- {name}: {nr:.1f} / {nl:.1f} / {nc:.1f}" + (" (cannot rest on its caster)" if nc < 0 else ""))
    L += [""] + _sweep_table(result["payload"], "payload") + [""]
    L += ["The same with the wheel torque below the lighter wheel's traction (0.75 μ N R):", ""]
    L += _sweep_table(result["payload_limited"], "payload, torque limit") + [""]
    L += ["With `controller.limits.physical: true` (μ = 1; the controller's nominal robot does not know the "
          "payload):", ""]
    L += _sweep_table(result["payload_physical"], "payload, physical limits") + [""]
    L += ["## A hand-written robot (config/robots/small_wheels.xml)", "",
          "Wheels of 7 cm radius on a 0.19 m half-track, named joints with outward axes, geared motors "
          "(config/robots/small_wheels.yaml is the scenario with the matching nominal robot).", ""]
    rows = [dict(r, setting="small_wheels") for r in result["user_robot"]]
    L += _sweep_table(rows, "robot") + ["", "![hand-written robot](user_robot.png)", ""]
    return L


if __name__ == "__main__":
    raise SystemExit(main())
