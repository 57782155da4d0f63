"""A softmax (multinomial logistic) model, yes / no / other or intents / other, as data.

Learned by ``hrc asr calibrate`` (Newton's method with L2 on the weights,
or, for the intent model's hundreds of features and classes, linear
discriminant analysis; both closed or convergent, so the same clips always
give the same numbers) and shipped in
``asr_calibration.yaml``; deciding is a dot product and a softmax.
"""

from __future__ import annotations

import base64
import binascii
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

    @classmethod
    def fit_lda(cls, x: np.ndarray, labels: list[str], classes: list[str], shrinkage: float = 0.1) -> "SoftmaxModel":
        """Linear discriminant analysis (scikit-learn, shrunk covariance): Gaussian classes sharing one covariance,
        whose posterior is exactly a softmax of linear scores.  Closed form, so hundreds of features and classes
        learn in seconds, and the same samples always give the same numbers."""
        from sklearn.discriminant_analysis import LinearDiscriminantAnalysis

        x = np.asarray(x, dtype=np.float64)
        mean, scale = x.mean(axis=0), x.std(axis=0) + 1e-6
        fitted = LinearDiscriminantAnalysis(solver="lsqr", shrinkage=shrinkage).fit((x - mean) / scale, labels)
        missing = [k for k in classes if k not in fitted.classes_]
        if missing:
            raise ValueError(f"nothing to learn class {missing[0]!r} from")
        order = [list(fitted.classes_).index(k) for k in classes]
        return cls(list(classes), mean, scale, np.r_[fitted.coef_[order].T, fitted.intercept_[order][None, :]])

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

    def to_dict(self, packed: bool = False) -> dict:
        """As data; ``packed``: the numbers as base64 of little-endian float32 (a model of many classes)."""
        if packed:
            return {"classes": list(self.classes), "packed": "float32-base64", "shape": list(self.weights.shape),
                    "mean": _pack(self.mean), "scale": _pack(self.scale), "weights": _pack(self.weights)}
        return {"classes": list(self.classes), "mean": _rounded(self.mean), "scale": _rounded(self.scale),
                "weights": [_rounded(row) for row in self.weights]}

    @classmethod
    def from_dict(cls, data: dict, features: int | None = None) -> "SoftmaxModel":
        """Raise ValueError naming what is wrong with a stored model."""
        try:
            if data.get("packed"):
                rows, columns = (int(v) for v in data["shape"])
                model = cls(list(data["classes"]), _unpack(data["mean"]), _unpack(data["scale"]),
                            _unpack(data["weights"]).reshape(rows, columns))
            else:
                model = cls(list(data["classes"]), np.asarray(data["mean"], dtype=np.float64),
                            np.asarray(data["scale"], dtype=np.float64), np.asarray(data["weights"], dtype=np.float64))
        except (KeyError, TypeError, ValueError, binascii.Error) as err:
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


def _pack(values: np.ndarray) -> str:
    return base64.b64encode(np.asarray(values, dtype="<f4").tobytes()).decode()


def _unpack(text: str) -> np.ndarray:
    return np.frombuffer(base64.b64decode(text, validate=True), dtype="<f4").astype(np.float64)


def _rounded(values) -> list[float]:
    return [round(float(v), 6) for v in values]
