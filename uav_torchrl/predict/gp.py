"""Multi-output GP regression of future target accelerations (Sec 3.3, RBF kernel), with GPyTorch.

Formulation, chosen by measurement (``benchmarks/gp_predictor.py --batch-independent``: 1,500 pairs,
40 inputs, 20 outputs, 64 queries, this 2-core CPU): all outputs share one GPyTorch RBF kernel, so
conditioning is one Cholesky of K(X, X) + noise I with the 2m outputs as right-hand sides, and a
batched prediction is two matrix products and a triangular solve: 0.33 s to fit (hyper-parameter
learning included) and 2.3 ms per prediction. GPyTorch's batch-independent multi-output ExactGP (one
kernel and Cholesky per output; ``max_cholesky_size`` raised past the default 800 so it does not
switch to iterative solves, ``fast_pred_var`` on) needed 1.3 s to condition with fixed
hyper-parameters and 32 ms per prediction, missing the 5 ms target. Hyper-parameters (length-scale,
output scale, noise) are learned by GPyTorch's exact marginal likelihood on a random subset of the
pairs, or fixed by config.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gpytorch
import torch

from uav_torchrl.validation import positive_number

from .data import positive_int


class _SharedKernelGP(gpytorch.models.ExactGP):
    """ExactGP over a batch of outputs that all share one kernel (for learning hyper-parameters)."""

    def __init__(self, x: torch.Tensor, y: torch.Tensor, likelihood: gpytorch.likelihoods.Likelihood) -> None:
        super().__init__(x, y, likelihood)
        self.mean_module = gpytorch.means.ZeroMean()
        self.covar_module = gpytorch.kernels.ScaleKernel(gpytorch.kernels.RBFKernel())

    def forward(self, x: torch.Tensor) -> gpytorch.distributions.MultivariateNormal:
        return gpytorch.distributions.MultivariateNormal(self.mean_module(x), self.covar_module(x))


class GPAccelerationPredictor:
    """Predicts the next m accelerations (mean and variance) from the last w, K(Xi, Xj) = exp(-|Xi - Xj|^2 / 2 s^2)
    scaled by a learned output scale (Sec 3.3, predictive mean and covariance formulas)."""

    def __init__(
        self,
        w: int = 20,
        m: int = 10,
        lengthscale: float | None = None,
        noise: float | None = None,
        learn_subset: int = 200,
        learn_iters: int = 20,
        max_train: int = 1500,
        seed: int = 0,
    ) -> None:
        self.w, self.m = positive_int("w", w), positive_int("m", m)
        for key, val in (("lengthscale", lengthscale), ("noise", noise)):
            if val is not None:
                positive_number(f"predict.{key}", val)
        self.fixed_lengthscale, self.fixed_noise = lengthscale, noise
        self.learn_subset = positive_int("learn_subset", learn_subset)
        self.learn_iters = positive_int("learn_iters", learn_iters)
        self.max_train = positive_int("fit_pairs", max_train)  # the config key
        self.seed = seed
        self.kernel = gpytorch.kernels.ScaleKernel(gpytorch.kernels.RBFKernel())
        self.noise = 1e-2
        self._x: torch.Tensor | None = None
        self._chol: torch.Tensor | None = None
        self._alpha: torch.Tensor | None = None
        self._y_mean: torch.Tensor | None = None

    @property
    def fitted(self) -> bool:
        return self._x is not None

    def _learn(self, x: torch.Tensor, y: torch.Tensor) -> None:
        g = torch.Generator().manual_seed(self.seed)
        idx = torch.randperm(len(x), generator=g)[: self.learn_subset]
        xs, ys = x[idx], y[idx].T.contiguous()  # outputs as a batch sharing the kernel
        likelihood = gpytorch.likelihoods.GaussianLikelihood(batch_shape=torch.Size([ys.shape[0]]))
        model = _SharedKernelGP(xs, ys, likelihood)
        model.covar_module.base_kernel.lengthscale = float(torch.cdist(xs, xs).median().clamp(min=1e-3))
        likelihood.noise = float(ys.var()) * 0.1 + 1e-4
        if self.fixed_lengthscale is not None:
            model.covar_module.base_kernel.lengthscale = self.fixed_lengthscale
            model.covar_module.base_kernel.raw_lengthscale.requires_grad_(False)
        if self.fixed_noise is not None:
            likelihood.noise = self.fixed_noise
            likelihood.noise_covar.raw_noise.requires_grad_(False)
        model.train()
        likelihood.train()
        params = [p for p in model.parameters() if p.requires_grad]
        if params:
            opt = torch.optim.Adam(params, lr=0.1)
            mll = gpytorch.mlls.ExactMarginalLogLikelihood(likelihood, model)
            for _ in range(self.learn_iters):
                opt.zero_grad()
                loss = -mll(model(xs), ys).sum()
                loss.backward()
                opt.step()
        self.kernel.load_state_dict(model.covar_module.state_dict())
        self.noise = float(likelihood.noise.detach().mean())

    def fit(self, x: torch.Tensor, y: torch.Tensor) -> GPAccelerationPredictor:
        """Learn hyper-parameters on a subset, then condition on (at most ``max_train``) pairs."""
        x, y = torch.as_tensor(x, dtype=torch.float64), torch.as_tensor(y, dtype=torch.float64)
        if x.ndim != 2 or x.shape[1] != 2 * self.w or y.shape != (len(x), 2 * self.m):
            raise ValueError(
                f"fit expects X [N, {2 * self.w}] and Y [N, {2 * self.m}], got {tuple(x.shape)}, {tuple(y.shape)}"
            )
        if bool(x.isnan().any() or y.isnan().any()):
            raise ValueError("fit: NaN in the training pairs (windows with gaps must be dropped)")
        if len(x) == 0:
            self._x = None
            return self
        x, y = x[-self.max_train :], y[-self.max_train :]
        self._y_mean = y.mean(dim=0)
        yc = y - self._y_mean
        self.kernel = self.kernel.double()
        with torch.enable_grad():
            self._learn(x.float(), yc.float())
        self.kernel = self.kernel.double()
        self._chol = self._cholesky(x)
        with torch.no_grad():
            self._alpha = torch.cholesky_solve(yc, self._chol)
        self._x = x
        return self

    @torch.no_grad()
    def _cholesky(self, x: torch.Tensor) -> torch.Tensor:
        """L with L L^T = K(X, X) + noise I: the same operations at fit and at load, so a reloaded predictor
        predicts bit for bit what the fitted one did."""
        return torch.linalg.cholesky(self.kernel(x).to_dense() + self.noise * torch.eye(len(x), dtype=x.dtype))

    @torch.no_grad()
    def predict(self, xq: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Mean and variance [B, m, 2] of the next m accelerations for queries [B, 2w], in one call:
        mu = K(X*, X) K^-1 Y, var = k(x*, x*) - K(X*, X) K^-1 K(X, X*) (+ noise)."""
        if not self.fitted:
            raise RuntimeError("GPAccelerationPredictor.predict before fit")
        assert self._chol is not None and self._alpha is not None and self._y_mean is not None
        xq = torch.as_tensor(xq, dtype=torch.float64).reshape(-1, 2 * self.w)
        ks = self.kernel(xq, self._x).to_dense()
        mean = ks @ self._alpha + self._y_mean
        v = torch.linalg.solve_triangular(self._chol, ks.T, upper=False)
        var = (self.kernel.outputscale - (v * v).sum(dim=0)).clamp(min=0) + self.noise
        b = len(xq)
        return mean.reshape(b, self.m, 2).float(), var[:, None, None].expand(b, self.m, 2).float()

    def state_dict(self) -> dict[str, Any]:
        return {
            "w": self.w,
            "m": self.m,
            "noise": self.noise,
            "kernel": self.kernel.state_dict(),
            "x": self._x,  # the Cholesky factor is left out (N x N doubles, 18 MB at N = 1500): recomputed on load
            "alpha": self._alpha,
            "y_mean": self._y_mean,
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore a fitted predictor; a state from another w/m or with broken tensors is refused."""
        try:
            if (state["w"], state["m"]) != (self.w, self.m):
                raise ValueError(f"predictor state is for w={state['w']}, m={state['m']}, not w={self.w}, m={self.m}")
            x, chol, alpha = state["x"], state.get("chol"), state["alpha"]  # states in an older format hold chol
            if x is not None and (
                (chol is not None and chol.shape != (len(x), len(x))) or alpha.shape != (len(x), 2 * self.m)
            ):
                raise ValueError("predictor state has inconsistent tensor shapes")
            self.kernel.load_state_dict(state["kernel"])
            self.kernel = self.kernel.double()
            self.noise = float(state["noise"])
            if x is not None and chol is None:
                chol = self._cholesky(x)
            self._x, self._chol, self._alpha, self._y_mean = x, chol, alpha, state["y_mean"]
        except (KeyError, TypeError, AttributeError, RuntimeError) as err:
            raise ValueError(f"corrupt predictor state: {err!r}") from err

    def save(self, path: str | Path) -> None:
        """Write atomically (temp file + rename)."""
        path = Path(path)
        tmp = path.with_name(path.name + ".tmp")
        torch.save(self.state_dict(), tmp)
        tmp.replace(path)

    @classmethod
    def load(cls, path: str | Path, **kw: Any) -> GPAccelerationPredictor:
        try:
            state = torch.load(path, weights_only=False)
        except Exception as err:  # truncated or not a torch file
            raise ValueError(f"predictor file {str(path)!r} is corrupt or unreadable: {err}") from err
        if not isinstance(state, dict):
            raise ValueError(f"predictor file {str(path)!r} is corrupt: not a state dict")
        pred = cls(w=state.get("w", 20), m=state.get("m", 10), **kw)
        pred.load_state_dict(state)
        return pred


def integrate(
    position: torch.Tensor, velocity: torch.Tensor, accel_mean: torch.Tensor, accel_var: torch.Tensor, dt: float = 1.0
) -> tuple[torch.Tensor, torch.Tensor]:
    """Positions [B, m, 2] and their variance [B, m] from predicted accelerations (Sec 3.3):
    v_{k+1} = v_k + a_k dt, p_{k+1} = p_k + v_{k+1} dt. Accelerations are taken independent, so
    var(v_k) = sum_{j<=k} var(a_j) dt^2 and var(p_k) = sum_{j<=k} var(v_j) dt^2 (per axis, averaged)."""
    vel = velocity[:, None, :] + torch.cumsum(accel_mean, dim=1) * dt
    pos = position[:, None, :] + torch.cumsum(vel, dim=1) * dt
    var_v = torch.cumsum(accel_var, dim=1) * dt * dt
    var_p = torch.cumsum(var_v, dim=1) * dt * dt
    return pos, var_p.mean(dim=-1)
