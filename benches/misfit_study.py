#!/usr/bin/env python3
"""The deliberate-misfit study of the misfit-aware intervals (issue 13, point 4).

Synthesises SEEDS trials of the bag reference craft per case, each with one deliberate misfit
between the data and the model the fit uses, fits the default free parameters (rtf, the sea
estimated) with the craft file as given, and reports per case: how often the statistical and the
misfit-aware 95 % intervals hold the truth (the craft file's values), the median width ratio
misfit-aware / statistical, the median chi2/dof and how many fits ended with an `ok` verdict.

    python3 benches/misfit_study.py [--cobble target/release/cobble] [--seeds 20] [--cases a,b]

The short-crested case synthesises a cos² sea (`sea.spreading_s = 1`, MODEL.md §11.7, 24
independent headings) and fits the craft file's long-crested model to it; the
short_crested_modelled case fits the model with the same spreading, and short_crested_free the
long-crested model with `sea.spreading_s` freed (estimated beside the craft parameters).

Standard library only; the trials and fits go to a temporary folder. On two cores a fit takes
3–30 s with a long-crested model, about a minute with the spreading modelled and 2–7 minutes
with it freed (the ten short_crested_free seeds: about 40 minutes).
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CRAFT = os.path.join(ROOT, "trials", "crafts", "ses35_bag.toml")
FREE = ["bag.dvc_dpc", "bag.dvb_dpc", "seals.stern.mean_gap", "mass.pitch_inertia"]

# case -> (what it is, extra synth arguments, craft edits for the fitted model[, extra fit
# arguments])
CASES = {
    "well": ("well specified (the reference)", [], {}),
    "nuisance": (
        "held nuisance wrong: the data's bow constant area 0.15 m², the model's 0",
        ["--set", "seals.bow.constant_area=0.15"],
        {},
    ),
    "n_modes": (
        "the data with 24 acoustic modes, the model with 6",
        [],
        {"n_modes = 24": "n_modes = 6"},
    ),
    "noise": (
        "sensor noise 5x the craft file's [synth] values in the data",
        ["--set", "synth.noise_pressure_pa=10", "--set", "synth.noise_acceleration=0.05"],
        {},
    ),
    "short_crested": (
        "a short-crested sea in the data (cos², s = 1), a long-crested one in the model",
        ["--set", "sea.spreading_s=1"],
        {},
    ),
    "short_crested_modelled": (
        "the same cos² sea in the data and in the model (sea.spreading_s = 1 in both)",
        ["--set", "sea.spreading_s=1"],
        {"spreading_s = 0.0": "spreading_s = 1.0"},
    ),
    "short_crested_free": (
        "the same cos² sea in the data, a long-crested model with sea.spreading_s freed",
        ["--set", "sea.spreading_s=1"],
        {},
        ["--free", ",".join(FREE + ["sea.spreading_s"])],
    ),
    "nonlinear": (
        "the nonlinear time-domain engine (exact leakage, adiabatic air, fan curve)",
        ["--engine", "nonlinear"],
        {},
    ),
}


def truth(craft_text):
    values = {}
    section = ""
    for line in craft_text.splitlines():
        s = line.split("#")[0].strip()
        if s.startswith("["):
            section = s.strip("[]")
        elif "=" in s:
            k, v = (x.strip() for x in s.split("=", 1))
            try:
                values[f"{section}.{k}"] = float(v)
            except ValueError:
                pass
    return {p: values[p] for p in FREE}


def run(cmd):
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode not in (0, 4):
        sys.exit(f"{' '.join(cmd)}: exit {r.returncode}\n{r.stderr}")
    return r


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--cobble", default=os.path.join(ROOT, "target", "release", "cobble"))
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--cases", default=",".join(CASES))
    ap.add_argument("--json", help="write the per-fit rows here")
    ap.add_argument("--table", help="only print the table of the rows in this --json file")
    a = ap.parse_args()
    if a.table:
        table(json.load(open(a.table)), a.cases.split(","))
        return
    text = open(CRAFT).read()
    want = truth(text)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for case in a.cases.split(","):
            what, synth_args, edits, *fit_args = CASES[case]
            fit_args = fit_args[0] if fit_args else []
            model = text
            for old, new in edits.items():
                assert old in model, old
                model = model.replace(old, new)
            craft = os.path.join(tmp, f"{case}.toml")
            open(craft, "w").write(model)
            for seed in range(1, a.seeds + 1):
                log = os.path.join(tmp, f"{case}_{seed}.parquet")
                run([a.cobble, "synth", "--craft", CRAFT, "--speed-kn", "40", "--hs", "0.3",
                     "--tp", "2.6", "--seed", str(1000 + seed), "--name", f"{case}_{seed}",
                     *synth_args, "--out", log])
                out = os.path.join(tmp, f"{case}_{seed}_fit")
                run([a.cobble, "fit", log, "--craft", craft, *fit_args, "--out", out])
                j = json.load(open(os.path.join(out, "fit.json")))
                for e in j["parameters"]:
                    if e["path"] not in want:  # a freed nuisance (the spreading): its estimate
                        print(f"{case} seed {seed}: {e['path']} {e['value']:.3f} "
                              f"(95 %: {e['honest_ci95'][0]:.3f} … {e['honest_ci95'][1]:.3f})",
                              file=sys.stderr, flush=True)
                        continue
                    t = want[e["path"]]
                    rows.append({
                        "case": case, "seed": seed, "path": e["path"], "truth": t,
                        "value": e["value"],
                        "stat_hit": e["ci95"][0] <= t <= e["ci95"][1],
                        "honest_hit": e["honest_ci95"][0] <= t <= e["honest_ci95"][1],
                        "ratio": e["honest_std_error"] / e["std_error"],
                        "chi2": j["chi2_per_dof"], "ok": j["verdict"]["ok"],
                        "discrepancy": j["discrepancy"]["variance"],
                        "discrepancy_phi": j["discrepancy"]["phi"],
                    })
                print(f"{case} seed {seed}: chi2/dof {j['chi2_per_dof']:.2f} "
                      f"{j['verdict']['summary']}", file=sys.stderr, flush=True)
                if a.json:  # after every fit, so an interrupted study keeps what it did
                    json.dump(rows, open(a.json, "w"), indent=1)
    table(rows, a.cases.split(","))


def table(rows, cases):
    print("| case | statistical | misfit-aware | width ratio (median, max) | chi2/dof (median) | ok fits |")
    print("|---|---|---|---|---|---|")
    for case in cases:
        r = [x for x in rows if x["case"] == case]
        n = len(r)
        if n == 0:
            continue
        fits = {x["seed"]: x for x in r}.values()
        print(f"| {case}: {CASES[case][0]} | {sum(x['stat_hit'] for x in r)}/{n} "
              f"| {sum(x['honest_hit'] for x in r)}/{n} "
              f"| {statistics.median(x['ratio'] for x in r):.2f}, {max(x['ratio'] for x in r):.2f} "
              f"| {statistics.median(x['chi2'] for x in fits):.2f} "
              f"| {sum(x['ok'] for x in fits)}/{len(fits)} |")


if __name__ == "__main__":
    main()
