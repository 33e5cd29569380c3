#!/usr/bin/env python3
"""Peer for irispath's Welch PSD (converters/src/labels/psd): reads one JSON case, or a JSON list
of cases, from stdin and prints the same shape back, computed with scipy.signal.welch and
scipy.integrate.trapezoid.

A case: {"x": [...], "fs": float, "nperseg": int, "noverlap": int | null, "nfft": int | null
(optional), "window": "hann" | ["tukey", alpha], "detrend": "constant" | "linear" | "none",
"scaling": "density" | "spectrum", "average": "mean" | "median", "onesided": bool (optional,
default true), "band": [lo, hi]}.

Its answer: {"freqs": [...], "power": [...], "band_trapezoid": float, "band_rectangle": float}
(the band areas null when the spectrum is two-sided). The band holds the bins with
lo <= f <= hi, each edge widened by 1e-9 bin widths (irispath's BAND_EDGE_TOLERANCE);
band_rectangle = sum(power in band) * (freqs[1] - freqs[0]).
"""
import json
import sys
import warnings

import numpy as np
from scipy import integrate, signal

BAND_EDGE_TOLERANCE = 1e-9


def one(case):
    x = np.asarray(case["x"], dtype=np.float64)
    fs = float(case["fs"])
    window = case["window"]
    if isinstance(window, list):
        window = tuple(window)
    detrend = case["detrend"]
    if detrend == "none":
        detrend = False
    onesided = case.get("onesided", True)
    with warnings.catch_warnings():
        # nperseg > len(x): scipy warns and uses len(x), which is what is being checked.
        warnings.simplefilter("ignore", UserWarning)
        freqs, power = signal.welch(
            x, fs=fs, window=window, nperseg=case["nperseg"], noverlap=case["noverlap"],
            nfft=case.get("nfft"), detrend=detrend, return_onesided=onesided,
            scaling=case["scaling"], average=case["average"])
    out = {"freqs": freqs.tolist(), "power": power.tolist(),
           "band_trapezoid": None, "band_rectangle": None}
    if onesided:
        nfft = case.get("nfft") or min(int(case["nperseg"]), len(x))
        df = freqs[1] - freqs[0] if len(freqs) > 1 else fs / nfft
        lo, hi = case["band"]
        eps = BAND_EDGE_TOLERANCE * df
        mask = (freqs >= lo - eps) & (freqs <= hi + eps)
        out["band_trapezoid"] = float(integrate.trapezoid(power[mask], freqs[mask]))
        out["band_rectangle"] = float(np.sum(power[mask]) * df)
    return out


def main():
    cases = json.load(sys.stdin)
    if isinstance(cases, list):
        json.dump([one(c) for c in cases], sys.stdout)
    else:
        json.dump(one(cases), sys.stdout)


if __name__ == "__main__":
    main()
