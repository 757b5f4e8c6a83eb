"""The letter's Fig. 1 from Python: a small Monte-Carlo experiment on the unicycle, then the three
panels (RMS of the final error, lambda_min of the filter's information, solve time) with
standard-deviation whiskers, in the letter's pairing (random and AS paths estimated by the EKF,
AS-FL paths by the flat EKF).

    pip install ./python matplotlib      # matplotlib is optional: only this example needs it
    python3 python/examples/fig1.py [--paths 20] [--runs 5] [--out fig1.png]
"""

import argparse

import flatsense


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="unicycle")
    parser.add_argument("--paths", type=int, default=20)
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--out", default="fig1.png")
    args = parser.parse_args()
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise SystemExit("this example draws with matplotlib: pip install matplotlib")

    scenario = flatsense.Scenario.load(args.scenario)
    results = scenario.experiment(paths=args.paths, runs=args.runs, methods=["random", "as", "as-fl"])
    summary = results.summary
    methods = ["random", "as", "as-fl"]
    panels = [
        ("letter.rms_final", "RMS of the final error"),
        ("letter.lambda_min_info", "λmin(P⁻¹(t_f))"),
        ("solve_seconds", "solve time (s)"),
    ]
    figure, axes = plt.subplots(1, 3, figsize=(11, 3.4))
    for axis, (key, title) in zip(axes, panels):
        shown = [m for m in methods if key in summary[m] and not (key == "solve_seconds" and m == "random")]
        means = [summary[m][key]["mean"] for m in shown]
        stds = [summary[m][key]["std"] for m in shown]
        axis.bar(shown, means, yerr=stds, capsize=4, color=["#7f7f7f", "#1f77b4", "#ff7f0e"][-len(shown):])
        axis.set_title(title)
    figure.suptitle(f"{scenario.name}: {args.paths} paths x {args.runs} runs (flatsense)")
    figure.tight_layout()
    figure.savefig(args.out, dpi=150)
    print(f"wrote {args.out}; p-values:")
    for c in results.comparisons:
        if c["estimator"] == "letter" and c["metric"] in ("rms_final", "lambda_min_info"):
            gain = "n/a" if c["improvement_percent"] is None else f"{c['improvement_percent']:+.1f} %"
            p = "n/a" if c["p_value"] is None else f"{c['p_value']:.3g}"
            print(f"  {c['a']} vs {c['b']} {c['metric']}: {gain}, p = {p}")


if __name__ == "__main__":
    main()
