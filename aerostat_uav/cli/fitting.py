"""``fit``, ``validate`` and ``diagnose``: the model against a measured flight."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from ..io import check_writable
from .common import UsageError, add_output, add_vehicle_source, load_log, load_vehicle, number

#: Place of these commands in ``aerostat-sim --help``.
ORDER = 30


def _jobs(text: str) -> int:
    """An argparse type: a whole number of processes, 1 to 64."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if not 1 <= value <= 64:
        raise argparse.ArgumentTypeError(f"{text!r} is out of range: allowed 1 to 64 (processes)")
    return value


def _metrics_rows(label, vehicle, series, horizons):
    from ..fitting import score

    rows = []
    for h in horizons:
        result = score(vehicle, series, h, reference="hold")
        for channel, m in result["channels"].items():
            rows.append({"log": series.name, "model": label, "horizon_s": result["horizon_s"], "channel": channel,
                         "rmse": m["rmse"], "fit_pct": m["fit_pct"], "rmse_hold": m["rmse_hold"],
                         "skill": m["skill"]})
    return rows


def _name_list(text: str | None, option: str, allowed, what: str):
    """``OPTION a,b,c`` → a tuple of names from ``allowed`` (None when the option is not given);
    one line naming the option and what is allowed for an empty list, an unknown or a repeated name."""
    if text is None:
        return None
    names = tuple(n.strip() for n in text.split(",") if n.strip())
    if not names:
        raise UsageError(f"{option} is empty: allowed a comma-separated list of {', '.join(allowed)}")
    for n in names:
        if n not in allowed:
            raise UsageError(f"{option}: unknown {what} {n!r}: allowed {', '.join(allowed)}")
    if len(set(names)) != len(names):
        raise UsageError(f"{option} names a {what} twice: {text!r}")
    return names


def parse_parameters(text: str | None):
    """``--parameters a,b,c`` → a tuple of registry names (None: the staged baseline)."""
    from ..fitting import PARAMETERS

    return _name_list(text, "--parameters", PARAMETERS, "parameter")


def parse_channels(text: str | None):
    """``--channels a,b`` → a tuple of fitted channels (None: every channel a log has)."""
    from ..fitting import CHANNELS

    return _name_list(text, "--channels", CHANNELS, "channel")


def bound_lines(result) -> list[str]:
    """One line per fitted parameter at a bound: a finding, not a result."""
    return [f"{name} at {side} bound {bound:g}: a finding, not a result (the data push it past its range; "
            "suspect a missing effect)" for name, (side, bound) in result.at_bound.items()]


def write_fit_outputs(paths, vehicle, table, figures, *, overwrite: bool):
    """The fitted vehicle (TOML), the metrics (CSV) and the report (PDF), all or none."""
    from ..io import atomic_paths
    from ..params import dumps_toml
    from ..reporting import pdf as pdf_report  # looked up at call time: a test can make it fail

    with atomic_paths([paths["toml"], paths["csv"], paths["pdf"]], overwrite=overwrite) as (toml, csv, pdf):
        toml.write_text(dumps_toml(vehicle.to_dict()))
        table.to_csv(csv, index=False, float_format="%.6g")
        pdf_report.write_pdf(pdf, figures, overwrite=True)


def with_log_aerostat(vehicle, logs):
    """``vehicle`` with the aerostat the logs' headers declare (``aerostat_volume_m3``) when it
    has none, as ``diagnose`` does; logs that declare different envelopes are refused."""
    from ..params import Aerostat

    volumes = sorted({float(log.aerostat_volume_m3) for log in logs})
    if vehicle.aerostat is not None or volumes == [0.0]:
        return vehicle
    if len(volumes) > 1:
        raise UsageError(f"the logs declare different aerostats ({', '.join(f'{v:g}' for v in volumes)} m³): "
                         "fit logs of one vehicle together, or give --vehicle with its envelope")
    return vehicle.with_aerostat(Aerostat(volume_m3=volumes[0]))


def cmd_fit(args) -> int:
    import pandas as pd

    from ..fitting import fit, prediction_trace, prepare
    from ..logs.segments import ERROR, check_log
    from ..reporting import measured_vs_simulated, text_page

    parameters = parse_parameters(args.parameters)
    channels = parse_channels(args.channels)
    if args.disturbance == "held" and parameters is None:
        raise UsageError("--disturbance held needs --parameters: the staged baseline is fitted without the observer")
    if channels is not None and parameters is None:
        raise UsageError("--channels needs --parameters: the staged baseline fits its own channels per stage")
    out = Path(args.out)
    paths = {k: out / f for k, f in (("toml", "fitted-vehicle.toml"), ("csv", "metrics.csv"), ("pdf", "fit-report.pdf"))}
    for p in paths.values():
        check_writable(p, args.force)
    logs = [load_log(p) for p in args.logs]
    base = with_log_aerostat(load_vehicle(args), logs)
    for log in logs:
        for finding in check_log(log):
            if finding.severity == ERROR:  # saturated_motor, no_airborne, negative_altitude
                raise UsageError(f"{log.meta['file']}: {finding}; refusing to fit it")
    series = [prepare(log, battery_v=base.battery.voltage_v, name=log.meta["file"]) for log in logs]
    kw = {} if channels is None else {"channels": channels}
    if args.disturbance == "held":
        # The moment observer in every window (vertical too when altitude is fitted): what the
        # attitude effects of docs/validation.md §3b are fitted with.
        from ..moment_observer import fit_observed

        result = fit_observed(series, base, parameters, horizon_s=args.horizon,
                              vertical=channels is None or "altitude_m" in channels, **kw)
    else:
        result = fit(series, base, parameters, horizon_s=args.horizon, **kw)
    print(result.table().to_string(index=False, float_format=lambda x: f"{x:.4g}"))
    print(result.message)
    for line in bound_lines(result):
        print(line)
    horizons = (series[0].dt, args.horizon, 1.0)
    rows = []
    for s in series:
        rows += _metrics_rows("before (preset)", base, s, horizons)
        rows += _metrics_rows("after (fitted)", result.vehicle, s, horizons)
    table = pd.DataFrame(rows)
    print(table.to_string(index=False, float_format=lambda x: f"{x:.4g}"))
    if args.disturbance == "held":
        print("metrics and figures: the plain model's prediction, without the observer the fit used "
              "(aerostat-sim validate --disturbance held scores it with the observer)")
    figures = []
    for s in series:
        meas, pred = prediction_trace(result.vehicle, s, 1.0)
        fig = measured_vs_simulated(meas, pred, [c for c in s.channels])
        fig.suptitle(f"{s.name}: measured vs 1 s prediction of the fitted model"
                     + (" (plain: without the observer it was fitted with)" if args.disturbance == "held" else ""))
        figures.append(fig)
    figures.append(text_page("Fitted parameters", result.table().to_string(index=False).splitlines()
                             + ["", result.message, *bound_lines(result)]))
    write_fit_outputs(paths, result.vehicle.replace(name=f"{base.name}-fitted"), table, figures,
                      overwrite=args.force)
    for p in paths.values():
        print(f"wrote {p}")
    return 0


#: What ``validate`` says of each window's initial state.
CAUSAL_NOTE = "initial rates and vertical speed from the log up to each window's start (causal)"


def cmd_validate(args) -> int:
    import json

    from ..fitting import prepare, score

    from ..disturbance_forecast import DEFAULT_REVERSION

    if args.reversion is not None and args.disturbance != "reverting":
        raise UsageError("--reversion needs --disturbance reverting")
    if args.logged_attitude == "firmware" and args.disturbance == "reverting":
        raise UsageError("--logged-attitude firmware: allowed with --disturbance none or held, not reverting")
    args.reversion = args.reversion or DEFAULT_REVERSION
    if args.disturbance != "none":
        args.reference = "hold"  # the observer's scores are against hold, as every forecast's
    log = load_log(args.log)
    vehicle = with_log_aerostat(load_vehicle(args), [log])
    # A forecast from each window's start: rates and vertical speed from the past only (the
    # centred derivative of ``fit`` would see 0.1 s past the start and flatter the skill).
    series = prepare(log, battery_v=vehicle.battery.voltage_v, name=log.meta["file"], causal=True)
    if args.start_vz == "accelerometer":
        from ..logs.format import ACCELEROMETER_COLUMNS
        from ..vertical_speed import DEFAULT_NOISE, with_accelerometer_vz

        aided = with_accelerometer_vz(series, log, DEFAULT_NOISE)
        if aided is None:
            raise UsageError(f"{args.log} logs no accelerometer ({', '.join(ACCELEROMETER_COLUMNS)}): "
                             "--start-vz accelerometer needs one; use --start-vz log")
        series = aided
    tilt = None
    if args.logged_attitude == "firmware":
        from ..attitude_estimate import DEFAULT_GAIN, accelerometer_tilt, airframe_rates
        from ..logs.format import ACCELEROMETER_COLUMNS

        tilt = accelerometer_tilt(series, log)
        if tilt is None:
            raise UsageError(f"{args.log} logs no accelerometer ({', '.join(ACCELEROMETER_COLUMNS)}): "
                             "--logged-attitude firmware needs one; use --logged-attitude airframe")
        series = airframe_rates(series, tilt, DEFAULT_GAIN)
        args.reference = "hold"
    if args.horizons:
        return _validate_skill(args, vehicle, series, tilt)
    result = _score(args, vehicle, series, args.horizon, args.reference, tilt)
    if args.json:
        obj = {"log": str(args.log), "horizon_s": result["horizon_s"], "windows": result["windows"],
               "causal": series.causal, "disturbance": _disturbance_json(args),
               "start_vertical_speed": _start_vz_json(args), "logged_attitude": _logged_attitude_json(args),
               "channels": result["channels"]}
        if args.reference:
            obj["reference"] = args.reference
        print(json.dumps(obj))
    else:
        print(f"{args.log}: {result['windows']} windows of {result['horizon_s']:g} s; {CAUSAL_NOTE}")
        if args.start_vz == "accelerometer":
            print(f"  {START_VZ_NOTE}")
        if args.logged_attitude == "firmware":
            print(f"  {FIRMWARE_NOTE}")
        if args.disturbance != "none":
            print(f"  {DISTURBANCE_NOTES[args.disturbance].format(r=args.reversion)}")
        for channel, m in result["channels"].items():
            tail = (f"   hold rmse {m['rmse_hold']:.4g}   skill {m['skill']:+.3f}" if args.reference else "")
            print(f"  {channel:12s} rmse {m['rmse']:.4g}   fit {m['fit_pct']:.1f} %{tail}")
        if args.reference:
            print("  skill = 1 - rmse/rmse_hold: 1 perfect, 0 no better than holding the last value, < 0 worse")
    return 0


#: What ``validate --disturbance`` adds to each window, as printed.
DISTURBANCE_NOTES = {
    "held": "disturbance: the moment observer's unmodelled acceleration from the 0.5 s before each window, held",
    "reverting": ("disturbance: the moment observer's, reverting over the window to its mean over the last "
                  "{r.slow_memory_s:g} s with tau {r.attitude_decay_s:g} s (rate axes), {r.vertical_decay_s:g} s "
                  "(vertical)"),
}


#: What ``validate --start-vz accelerometer`` does to each window's start, as printed.
START_VZ_NOTE = ("start vertical speed: the logged altitude and accelerometer fused by a causal Kalman filter "
                 "(vertical_speed, variances vertical_speed.DEFAULT_NOISE)")


#: What ``validate --logged-attitude firmware`` does, as printed.
FIRMWARE_NOTE = ("logged roll and pitch: the firmware's complementary filter of the model's rates and the "
                 "accelerometer's tilt (attitude_estimate, gain attitude_estimate.DEFAULT_GAIN, identified on "
                 "IST EXP_C: in sample on that log)")


def _logged_attitude_json(args):
    """The ``logged_attitude`` object of ``validate --json``."""
    if args.logged_attitude != "firmware":
        return {"model": "airframe"}
    from ..attitude_estimate import DEFAULT_GAIN

    return {"model": "firmware", "gain_roll": DEFAULT_GAIN.roll, "gain_pitch": DEFAULT_GAIN.pitch}


def _start_vz_json(args):
    """The ``start_vertical_speed`` object of ``validate --json``."""
    if args.start_vz != "accelerometer":
        return {"source": "log"}
    from ..vertical_speed import DEFAULT_NOISE

    return {"source": "accelerometer", **DEFAULT_NOISE._asdict()}


def _score(args, vehicle, series, horizon_s, reference, tilt=None):
    """One score of ``validate``: the plain model, or with the observer's disturbance held or
    reverting; with ``tilt`` (``--logged-attitude firmware``) seen through the firmware's filter."""
    from .. import disturbance_forecast, moment_observer
    from ..fitting import score

    if tilt is not None:
        from ..attitude_estimate import DEFAULT_GAIN, score_through_filter

        return score_through_filter(vehicle, series, tilt, DEFAULT_GAIN, horizon_s,
                                    observer=args.disturbance == "held")
    if args.disturbance == "held":
        return moment_observer.score_observed(vehicle, series, horizon_s, vertical=True)
    if args.disturbance == "reverting":
        return disturbance_forecast.score_reverting(vehicle, series, horizon_s, args.reversion)
    return score(vehicle, series, horizon_s, reference=reference)


def _disturbance_json(args):
    """The ``disturbance`` object of ``validate --json``; an infinite τ (held) is written ``null``."""
    import dataclasses
    import math

    if args.disturbance != "reverting":
        return {"forecast": args.disturbance}
    return {"forecast": "reverting", **{k: (None if math.isinf(v) else v)
                                        for k, v in dataclasses.asdict(args.reversion).items()}}


def _reversion(text: str):
    """``--reversion TAU_ATT,TAU_VERT,MEMORY`` [s], each a positive number (``inf`` holds that part)."""
    from ..disturbance_forecast import Reversion
    from ..validation import ParameterError

    parts = [x.strip() for x in text.split(",")]
    try:
        values = [float(x) for x in parts]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not three numbers TAU_ATT,TAU_VERT,MEMORY [s]") from None
    if len(values) != 3:
        raise argparse.ArgumentTypeError(f"{text!r} has {len(values)} values: expected TAU_ATT,TAU_VERT,MEMORY [s]")
    try:
        return Reversion(*values)
    except ParameterError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def _validate_skill(args, vehicle, series, tilt=None) -> int:
    """``validate --horizons``: skill against holding the last value at every horizon."""
    import json

    results = [_score(args, vehicle, series, h, "hold", tilt) for h in args.horizons]
    if args.json:
        print(json.dumps({"log": str(args.log), "reference": "hold", "causal": series.causal,
                          "disturbance": _disturbance_json(args), "start_vertical_speed": _start_vz_json(args),
                          "logged_attitude": _logged_attitude_json(args),
                          "horizons": [{"horizon_s": r["horizon_s"], "windows": r["windows"], "channels": r["channels"]}
                                       for r in results]}))
        return 0
    channels = list(results[0]["channels"])
    print(f"{args.log}: skill = 1 - rmse/rmse_hold (1 perfect, 0 no better than holding the last value, < 0 worse)")
    print(f"  {CAUSAL_NOTE}")
    if args.disturbance != "none":
        print(f"  {DISTURBANCE_NOTES[args.disturbance].format(r=args.reversion)}")
    if args.start_vz == "accelerometer":
        print(f"  {START_VZ_NOTE}")
    if args.logged_attitude == "firmware":
        print(f"  {FIRMWARE_NOTE}")
    print("  " + "horizon [s]".ljust(12) + "".join(f"{c:>12s}" for c in channels))
    for r in results:
        print("  " + f"{r['horizon_s']:<12g}" + "".join(f"{r['channels'][c]['skill']:>+12.3f}" for c in channels))
    return 0


def _horizon_list(text: str):
    parse = number(0.005, 10, "s")
    return tuple(parse(x) for x in text.split(",") if x.strip())


def cmd_diagnose(args) -> int:
    import json

    from ..diagnosis import apply_to, diagnose, format_application
    from ..reporting import diagnosis_paths, format_diagnosis, write_diagnosis

    vehicle = load_vehicle(args)
    log = load_log(args.log)
    others = [load_log(p) for p in (args.apply_to or [])]
    if args.out is not None:
        for p in diagnosis_paths(args.out).values():
            check_writable(p, args.force)
    if args.jobs > 1:
        from concurrent.futures import ProcessPoolExecutor

        with ProcessPoolExecutor(max_workers=args.jobs) as pool:
            result = diagnose(log, vehicle, horizon_s=args.horizon, rate_hz=args.rate, executor=pool)
    else:
        result = diagnose(log, vehicle, horizon_s=args.horizon, rate_hz=args.rate)
    result.log = str(args.log)
    applied = [apply_to(result, other, rate_hz=args.rate) for other in others]
    for a, path in zip(applied, args.apply_to or []):
        a.log = str(path)
    if args.json:
        obj = result.to_json()
        if applied:
            obj["applied_to"] = [a.to_json() for a in applied]
        print(json.dumps(obj))
    else:
        print(format_diagnosis(result))
        for a in applied:
            print()
            print(format_application(a))
    if args.out is not None:
        for p in write_diagnosis(result, args.out, overwrite=args.force):
            print(f"wrote {p}", file=sys.stderr if args.json else sys.stdout)
    return 0


def register(sub) -> None:
    fitp = sub.add_parser("fit", help="fit the model to flight logs; fitted vehicle, metrics and PDF",
                          description="Fit thrust gain, rotor time constant, drag and an inertia scale to one or "
                                      "more logs by short-horizon simulation error; write the fitted vehicle (TOML), "
                                      "a metrics table (CSV) and a PDF of measured vs simulated signals.")
    fitp.add_argument("logs", nargs="+", type=Path, metavar="LOG", help="native logs or navdata CSVs")
    add_vehicle_source(fitp, "ardrone2_measured", what="starting vehicle")
    fitp.add_argument("--horizon", type=number(0.01, 10, "s"), default=0.5,
                      help="prediction horizon of each window [s] (default: %(default)s)")
    fitp.add_argument("--parameters", metavar="A,B,...",
                      help="fit these registry parameters (fitting.PARAMETERS) together on all channels, instead "
                           "of the two-stage baseline")
    fitp.add_argument("--channels", metavar="A,B,...",
                      help="with --parameters: fit on these channels only (e.g. roll_deg,pitch_deg,yaw_deg) "
                           "(default: every channel the log has)")
    fitp.add_argument("--disturbance", choices=("none", "held"), default="none",
                      help="with --parameters: add to every window the unmodelled acceleration estimated from the "
                           "0.5 s of log before it, held (moment_observer.fit_observed; vertical too when altitude "
                           "is fitted), as the attitude effects of docs/validation.md 3b are fitted (e.g. "
                           "--parameters tilt_stiffness_nm) (default: %(default)s)")
    add_output(fitp, required=True)
    fitp.set_defaults(func=cmd_fit)

    val = sub.add_parser("validate", help="score a vehicle's prediction error on a log",
                         description="Score a vehicle on a log: RMSE and normalised fit per channel of its "
                                     "N-second prediction from the log's state at each window's start (rates "
                                     "and vertical speed from the past only: a forecast, as the skill against "
                                     "hold needs).")
    val.add_argument("log", type=Path, metavar="LOG")
    add_vehicle_source(val, "ardrone2_measured")
    val.add_argument("--horizon", type=number(0.005, 10, "s"), default=1.0,
                     help="prediction horizon [s] (default: %(default)s)")
    val.add_argument("--reference", choices=("hold",), default=None,
                     help="also score holding the last value over the same windows, and the skill "
                          "1 - RMSE/RMSE_hold per channel")
    val.add_argument("--horizons", type=_horizon_list, default=None, metavar="LIST",
                     help="comma-separated horizons [s], e.g. 0.1,0.25,0.5,1: print the skill against holding the "
                          "last value per channel at each (implies --reference hold)")
    val.add_argument("--disturbance", choices=("none", "held", "reverting"), default="none",
                     help="add the unmodelled acceleration estimated from the log before each window "
                          "(moment_observer; vertical too): none, held over the window, or reverting to its slow mean "
                          "(disturbance_forecast); always scored against hold (default: %(default)s)")
    val.add_argument("--reversion", type=_reversion, default=None, metavar="TAU_ATT,TAU_VERT,MEMORY",
                     help="with --disturbance reverting: correlation times of the rate axes and the vertical and "
                          "the slow mean's memory [s] ('inf' holds that part; in --json: null) (default: "
                          "disturbance_forecast.DEFAULT_REVERSION, chosen on IST EXP_C, docs/validation.md 3b)")
    val.add_argument("--start-vz", choices=("log", "accelerometer"), default="log",
                     help="each window's start vertical speed: the trailing slope of the logged altitude, or that "
                          "altitude fused with the logged accelerometer (vertical_speed; the log must have "
                          "acc_x/y/z_mps2) (default: %(default)s)")
    val.add_argument("--logged-attitude", choices=("airframe", "firmware"), default="airframe",
                     help="what the log's roll and pitch are: the airframe's attitude, or the firmware's "
                          "complementary filter of gyro and accelerometer (attitude_estimate; the log must have "
                          "acc_x/y/z_mps2; scored against hold; not with --disturbance reverting) "
                          "(default: %(default)s)")
    val.add_argument("--json", action="store_true", help="print one JSON object")
    val.set_defaults(func=cmd_validate)

    dia = sub.add_parser("diagnose", help="trace a log's residual to an effect the model lacks; error before and after",
                         description="Fit the baseline to a log, characterise the residual, try each candidate effect "
                                     "(ground_effect, rotor_drag, climb_inflow, battery_voltage, helium_leak, wind, "
                                     "cg_offset, latency, flapping, rotor_asymmetry, rate_damping, differential_lag; "
                                     "envelope_damping for a log that declares an aerostat), select those the data "
                                     "demand and the guardrails allow (no parameter at a bound, no channel worse by "
                                     "more than 10 %%) and report the error before and after.")
    dia.add_argument("log", type=Path, metavar="LOG", help="native log or navdata CSV")
    add_vehicle_source(dia, "ardrone2_measured", what="starting vehicle")
    dia.add_argument("--horizon", type=number(0.05, 5, "s"), default=0.5, help="window length [s] (default: %(default)s)")
    dia.add_argument("--rate", type=number(10, 400, "Hz"), default=100.0, help="resampling rate [Hz] (default: %(default)s)")
    dia.add_argument("--apply-to", action="append", type=Path, metavar="OTHER_LOG",
                     help="also score the diagnosed vehicle on this flight (repeatable): error before and after "
                          "per channel, with the skill against holding the last value")
    dia.add_argument("--jobs", type=_jobs, default=min(os.cpu_count() or 1, 4),
                     help="processes fitting each round's candidates side by side; the result is the same for any "
                          "number (default: the CPU count, at most 4: %(default)s)")
    dia.add_argument("--json", action="store_true", help="print one JSON object")
    add_output(dia, default_help="none: print only; with DIR also the report PDF, JSON and the fitted vehicle")
    dia.set_defaults(func=cmd_diagnose)
