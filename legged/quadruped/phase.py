"""Oscillation and phase-relationship measures of joint-angle signals.

All functions take ``signals`` of shape ``(n_signals, n_samples)`` sampled
every ``dt`` seconds (the control step) and work on the common dominant
frequency of the group, so "the four hips oscillate in a walking phase
relationship" is measured the same way in stage 3, stage 4 and the study.

Method (a discrete Fourier estimate, chosen over zero-crossing timing because
it stays defined for noisy, non-sinusoidal and clipped oscillations):

1. every signal is detrended (mean removed) and Hann-windowed;
2. the common frequency ``f0`` is the peak of the summed power spectrum,
   zero-padded ``PAD`` times and refined by parabolic interpolation on the
   log power; frequencies below two cycles per window are ignored;
3. a signal's phase is ``arg(sum_t w(t) x(t) exp(-2 pi i f0 t))`` — the DFT at
   exactly ``f0``; a lag is ``(phase_ref - phase_k) / 2 pi`` in cycles,
   wrapped to [0, 1): signal k peaks that fraction of a period after the
   reference;
4. a signal's coherence with ``f0`` is the share of its windowed AC power in
   the band ``f0 +- COHERENCE_BINS`` unpadded bins; 1 for a pure sine at
   ``f0``, ~0.81 for a square wave, ~0 for noise or another frequency.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

PAD = 8               # zero-padding factor of the frequency search [default]
COHERENCE_BINS = 1.5  # half-width in unpadded bins of the "at f0" band [default]


class PhaseEstimate(NamedTuple):
    """Common frequency, per-signal lag (cycles, [0, 1)), amplitude and coherence."""

    frequency: float          # Hz
    lags: np.ndarray          # (n,) cycles after signal ``ref``; lags[ref] == 0
    amplitudes: np.ndarray    # (n,) amplitude of the f0 component (same unit as signals)
    coherence: np.ndarray     # (n,) share of AC power near f0, in [0, 1]


def _windowed(signals: np.ndarray) -> np.ndarray:
    x = np.asarray(signals, dtype=np.float64)
    if x.ndim != 2 or x.shape[1] < 8:
        raise ValueError(f"signals must have shape (n, >=8), got {x.shape}")
    x = x - x.mean(axis=1, keepdims=True)
    return x * np.hanning(x.shape[1])[None, :]


def dominant_frequency(signals: np.ndarray, dt: float) -> float:
    """Peak frequency (Hz) of the summed power spectrum; 0.0 for flat signals."""
    xw = _windowed(signals)
    n = xw.shape[1]
    n_fft = PAD * n
    power = (np.abs(np.fft.rfft(xw, n=n_fft, axis=1)) ** 2).sum(axis=0)
    k_min = 2 * PAD                  # two cycles per window at least
    if power.size <= k_min + 1 or power[k_min:].max() <= 1e-30:
        return 0.0
    k = k_min + int(np.argmax(power[k_min:]))
    shift = 0.0
    if 0 < k < power.size - 1:       # parabolic refinement on the log power
        a, b, c = np.log(power[k - 1:k + 2] + 1e-300)
        den = a - 2.0 * b + c
        if den < 0.0:
            shift = 0.5 * (a - c) / den
    return (k + shift) / (n_fft * dt)


def estimate_phases(signals: np.ndarray, dt: float, ref: int = 0,
                    frequency: float | None = None) -> PhaseEstimate:
    """Phase lags of every signal relative to ``signals[ref]`` at their common frequency.

    >>> t = np.arange(200) * 0.032
    >>> s = np.stack([np.sin(2*np.pi*1.3*t), np.sin(2*np.pi*1.3*t - 2*np.pi*0.25)])
    >>> e = estimate_phases(s, 0.032)
    >>> round(float(e.frequency), 2), round(float(e.lags[1]), 2)
    (1.3, 0.25)
    """
    xw = _windowed(signals)
    n_sig, n = xw.shape
    if not 0 <= ref < n_sig:
        raise ValueError(f"ref must be in [0, {n_sig - 1}], got {ref}")
    f0 = dominant_frequency(signals, dt) if frequency is None else float(frequency)
    zeros = np.zeros(n_sig)
    if f0 <= 0.0:
        return PhaseEstimate(0.0, zeros, zeros.copy(), zeros.copy())
    t = np.arange(n) * dt
    basis = np.exp(-2j * np.pi * f0 * t)
    c = xw @ basis
    window_sum = np.hanning(n).sum()
    amplitudes = 2.0 * np.abs(c) / window_sum
    phases = np.angle(c)
    lags = np.mod((phases[ref] - phases) / (2.0 * np.pi), 1.0)
    lags[ref] = 0.0
    lags[lags > 1.0 - 1e-12] = 0.0
    coherence = band_coherence(xw, dt, f0)
    return PhaseEstimate(f0, lags, amplitudes, coherence)


def band_coherence(windowed: np.ndarray, dt: float, f0: float) -> np.ndarray:
    """Share of each (already windowed) signal's power within ``f0 +- COHERENCE_BINS`` bins."""
    n = windowed.shape[1]
    n_fft = PAD * n
    spec = np.abs(np.fft.rfft(windowed, n=n_fft, axis=1)) ** 2
    freqs = np.fft.rfftfreq(n_fft, dt)
    band = np.abs(freqs - f0) <= COHERENCE_BINS / (n * dt)
    total = spec.sum(axis=1)
    out = np.zeros(windowed.shape[0])
    ok = total > 1e-30
    out[ok] = spec[ok][:, band].sum(axis=1) / total[ok]
    return np.clip(out, 0.0, 1.0)


def lag_agreement(lags: np.ndarray, wanted: np.ndarray) -> np.ndarray:
    """Per-signal agreement (1 + cos(2 pi (lag - wanted))) / 2 in [0, 1]."""
    d = np.asarray(lags, dtype=np.float64) - np.asarray(wanted, dtype=np.float64)
    return 0.5 * (1.0 + np.cos(2.0 * np.pi * d))
