"""A crack-detection baseline on a rotorsweep dataset: what a machine's AMBs measure, nothing else.

    rotorsweep run sweeps/monte-carlo.json --out mc.parquet
    pip install pandas pyarrow scikit-learn
    python examples/baseline.py mc.parquet          # or mc.jsonl

Features (per AMB channel y, z of each bearing, displacement and current): the amplitudes of
1X..4X and the phases of 2X..4X relative to k times the 1X phase (phi_k - k phi_1: unchanged when
every rotor-fixed angle turns, so it is a property of the rotor, not of where the keyphasor mark
sits), plus the speed (an operating condition a machine knows). Targets: `class` (healthy /
one_crack / two_cracks) and `deepest_a_over_d`. Trained on split == "train", scored on "test".
With `clean_` columns in the file (sensors.clean_columns), the same model is also trained on the
clean simulator values, to show what the sensor model takes away. Clean values are only ever
under `clean_` names: a dataset of a sweep without a `sensors` section has no measured AMB
columns, so it is scored on the clean values alone (and says so).
"""

import sys

import numpy as np
import pandas as pd
from sklearn.ensemble import HistGradientBoostingClassifier, HistGradientBoostingRegressor
from sklearn.metrics import accuracy_score, mean_absolute_error


def load(path):
    if path.endswith(".parquet"):
        return pd.read_parquet(path)
    return pd.read_json(path, lines=True)


def features(df, prefix=""):
    cols = [c[len(prefix):-4] for c in df.columns if c.startswith(prefix + "amb") and c.endswith("_amp")]
    cols = [c for c in cols if not c.startswith("clean_")]
    out = {"speed_rad_s": df["speed_rad_s"].to_numpy()}
    for ch in cols:
        amp = np.stack(df[f"{prefix}{ch}_amp"].to_numpy())
        ph = np.stack(df[f"{prefix}{ch}_phase"].to_numpy())
        for k in range(1, 5):
            out[f"{ch}_A{k}"] = np.log10(np.abs(amp[:, k]) + 1e-18)
        for k in range(2, 5):
            d = ph[:, k] - k * ph[:, 1]
            out[f"{ch}_cos{k}"] = np.cos(d)
            out[f"{ch}_sin{k}"] = np.sin(d)
    return pd.DataFrame(out)


def score(df, prefix, label):
    train, test = df[df["split"] == "train"], df[df["split"] == "test"]
    xtr, xte = features(train, prefix), features(test, prefix)
    clf = HistGradientBoostingClassifier(random_state=0).fit(xtr, train["class"])
    acc = accuracy_score(test["class"], clf.predict(xte))
    cracked = train["n_cracks"] > 0
    reg = HistGradientBoostingRegressor(random_state=0).fit(xtr[cracked.to_numpy()], train["deepest_a_over_d"][cracked])
    tc = (test["n_cracks"] > 0).to_numpy()
    mae = mean_absolute_error(test["deepest_a_over_d"][tc], reg.predict(xte[tc]))
    chance = test["class"].value_counts(normalize=True).max()
    print(f"{label:>9}: class accuracy {acc:.3f} (majority class {chance:.3f}), a/D mean abs error {mae:.3f} "
          f"on {len(test)} test / {len(train)} train records")


def main():
    df = load(sys.argv[1] if len(sys.argv) > 1 else "mc.parquet")
    df = df[df["status"] == "ok"].reset_index(drop=True)
    if any(c.startswith("amb") and c.endswith("_amp") for c in df.columns):
        score(df, "", "measured")
    else:
        print("no measured AMB columns (the sweep has no sensors section): clean values only")
    if any(c.startswith("clean_amb") for c in df.columns):
        score(df, "clean_", "clean")


if __name__ == "__main__":
    main()
