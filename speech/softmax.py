"""A three-way logistic model, yes / no / other, as data.

Learned by ``hrc asr calibrate`` (Newton's method, L2 on the weights, so
the same clips always give the same numbers) and shipped in
``asr_calibration.yaml``; deciding is a dot product and a softmax.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

OTHER = "other"


@dataclass
class SoftmaxModel:
    classes: list[str]                # the last class is the reference, its weights all zero
    mean: np.ndarray                  # feature standardisation, learned with the weights
    scale: np.ndarray
    weights: np.ndarray               # (features + 1 bias) x classes, on standardised features

    @classmethod
    def fit(cls, x: np.ndarray, labels: list[str], classes: list[str], l2: float = 10.0,
            sample_weight: np.ndarray | None = None) -> "SoftmaxModel":
        x = np.asarray(x, dtype=np.float64)
        mean, scale = x.mean(axis=0), x.std(axis=0) + 1e-6
        z = np.c_[(x - mean) / scale, np.ones(len(x))]
        targets = np.eye(len(classes))[[classes.index(label) for label in labels]]
        weights = _newton(z, targets, l2, np.ones(len(x)) if sample_weight is None else sample_weight)
        return cls(list(classes), mean, scale, weights)

    def probabilities(self, x: np.ndarray) -> np.ndarray:
        """(n, features) or (features,) -> class probabilities, rows summing to 1."""
        x = np.atleast_2d(np.asarray(x, dtype=np.float64))
        z = np.c_[(x - self.mean) / self.scale, np.ones(len(x))]
        logits = z @ self.weights
        logits -= logits.max(axis=1, keepdims=True)
        p = np.exp(logits)
        return p / p.sum(axis=1, keepdims=True)

    def decide(self, x: np.ndarray) -> tuple[str, float]:
        """The most likely class and its probability, for one row."""
        p = self.probabilities(x)[0]
        best = int(np.argmax(p))
        return self.classes[best], float(p[best])

    def to_dict(self) -> dict:
        return {"classes": list(self.classes), "mean": _rounded(self.mean), "scale": _rounded(self.scale),
                "weights": [_rounded(row) for row in self.weights]}

    @classmethod
    def from_dict(cls, data: dict, features: int | None = None) -> "SoftmaxModel":
        """Raise ValueError naming what is wrong with a stored model."""
        try:
            model = cls(list(data["classes"]), np.asarray(data["mean"], dtype=np.float64),
                        np.asarray(data["scale"], dtype=np.float64), np.asarray(data["weights"], dtype=np.float64))
        except (KeyError, TypeError, ValueError) as err:
            raise ValueError(f"needs classes, mean, scale and weights ({type(err).__name__}: {err})") from None
        n = len(model.mean)
        if features is not None and n != features:
            raise ValueError(f"has {n} features, the recogniser gives {features}")
        if model.scale.shape != (n,) or model.weights.shape != (n + 1, len(model.classes)):
            raise ValueError(f"mean, scale and weights do not fit {n} features and {len(model.classes)} classes")
        if not (np.isfinite(model.weights).all() and np.isfinite(model.mean).all() and (model.scale > 0).all()):
            raise ValueError("has a weight, mean or scale that is not a finite number")
        return model


def _newton(z: np.ndarray, targets: np.ndarray, l2: float, sample_weight: np.ndarray) -> np.ndarray:
    """Weights of all classes but the last (the reference), by Newton's method on the penalised log-loss."""
    n, d = z.shape
    k = targets.shape[1] - 1
    penalty = l2 * np.r_[np.ones(d - 1), 0.0]             # the bias is not penalised
    w = np.zeros((d, k))
    for _ in range(50):
        logits = np.c_[z @ w, np.zeros(n)]
        logits -= logits.max(axis=1, keepdims=True)
        p = np.exp(logits)
        p = (p / p.sum(axis=1, keepdims=True))[:, :k]
        gradient = (z.T @ ((p - targets[:, :k]) * sample_weight[:, None]) + penalty[:, None] * w).T.ravel()
        hessian = np.zeros((k * d, k * d))
        for a in range(k):
            for b in range(k):
                curvature = sample_weight * p[:, a] * ((a == b) - p[:, b])
                hessian[a * d:(a + 1) * d, b * d:(b + 1) * d] = (z * curvature[:, None]).T @ z
        hessian += np.diag(np.tile(penalty, k)) + 1e-8 * np.eye(k * d)
        step = np.linalg.solve(hessian, gradient).reshape(k, d).T
        w -= step
        if np.abs(step).max() < 1e-7:
            break
    return np.c_[w, np.zeros(d)]


def _rounded(values) -> list[float]:
    return [round(float(v), 6) for v in values]
