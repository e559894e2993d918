"""GP predictor speed: fit at 1,500 pairs and a batched prediction for 64 lost targets, side by side
with scikit-learn's GaussianProcessRegressor on the same data (w = 20, m = 10: 40 inputs, 20 outputs).

Targets (this 2-core machine): fit <= 1 s, prediction <= 5 ms. ``pip install scikit-learn`` for the
comparison column (the ``bench`` extra). Run: ``python benchmarks/gp_predictor.py``.
"""

from __future__ import annotations

import time

import torch

from uav_torchrl.predict import GPAccelerationPredictor, sliding_pairs


def best_of(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def time_batch_independent(x: torch.Tensor, y: torch.Tensor, xq: torch.Tensor) -> tuple[float, float]:
    """GPyTorch's batch-independent multi-output ExactGP (one kernel per output), fixed hyper-parameters:
    seconds for the first prediction (conditioning) and for a repeated one."""
    import gpytorch

    t = y.shape[1]
    batch = torch.Size([t])

    class BatchIndependentGP(gpytorch.models.ExactGP):
        def __init__(self, likelihood: gpytorch.likelihoods.GaussianLikelihood) -> None:
            super().__init__(x, y.T.contiguous(), likelihood)
            self.mean_module = gpytorch.means.ZeroMean(batch_shape=batch)
            rbf = gpytorch.kernels.RBFKernel(batch_shape=batch)
            self.covar_module = gpytorch.kernels.ScaleKernel(rbf, batch_shape=batch)

        def forward(self, z: torch.Tensor) -> gpytorch.distributions.MultivariateNormal:
            return gpytorch.distributions.MultivariateNormal(self.mean_module(z), self.covar_module(z))

    likelihood = gpytorch.likelihoods.GaussianLikelihood(batch_shape=batch)
    model = BatchIndependentGP(likelihood).eval()
    likelihood.eval()

    def predict() -> None:
        out = model(xq)
        out.mean, out.variance  # noqa: B018  (forces the solves)

    with torch.no_grad(), gpytorch.settings.max_cholesky_size(4000), gpytorch.settings.fast_pred_var():
        first = best_of(predict, 1)
        again = best_of(predict, 3)
    return first, again


def main() -> None:
    import argparse

    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--sklearn-learn", action="store_true", help="also time sklearn with kernel learning (slow)")
    parser.add_argument(
        "--batch-independent", action="store_true", help="also time GPyTorch's batch-independent multi-output GP (slow)"
    )
    args = parser.parse_args()
    g = torch.Generator().manual_seed(0)
    t = torch.arange(4000.0)
    acc = torch.stack([0.2 * torch.sin(0.07 * t), 0.2 * torch.cos(0.05 * t)], 1) + 0.05 * torch.randn(
        4000, 2, generator=g
    )
    x, y = sliding_pairs(acc, 20, 10)
    x, y, xq = x[:1500], y[:1500], x[2000:2064]
    gp = GPAccelerationPredictor(w=20, m=10)
    fit_s = best_of(lambda: gp.fit(x, y), 3)
    gp.predict(xq)
    pred_s = best_of(lambda: gp.predict(xq), 20)
    print(f"torch {torch.__version__}, {torch.get_num_threads()} threads; 1,500 pairs, 64 queries")
    print(f"{'':28s} {'fit (s)':>9s} {'predict (ms)':>13s}")
    print(f"{'uav_torchrl (GPyTorch)':28s} {fit_s:9.3f} {pred_s * 1e3:13.2f}")
    if args.batch_independent:
        bi_fit, bi_pred = time_batch_independent(x, y, xq)
        print(f"{'GPyTorch batch-independent':28s} {bi_fit:9.3f} {bi_pred * 1e3:13.2f}")
    try:
        from sklearn.gaussian_process import GaussianProcessRegressor
        from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel
    except ImportError:
        print("scikit-learn not installed: no comparison")
        return
    xn, yn, qn = x.numpy(), y.numpy(), xq.numpy()
    variants = [("sklearn, fixed kernel", None)] + (
        [("sklearn, learned kernel", "fmin_l_bfgs_b")] if args.sklearn_learn else []
    )
    for label, opt in variants:
        sk = GaussianProcessRegressor(ConstantKernel() * RBF(2.0) + WhiteKernel(1e-2), optimizer=opt)
        sk_fit = best_of(lambda sk=sk: sk.fit(xn, yn), 1 if opt else 3)
        sk_pred = best_of(lambda sk=sk: sk.predict(qn, return_std=True), 10)
        print(f"{label:28s} {sk_fit:9.3f} {sk_pred * 1e3:13.2f}")
        if opt is None:
            print(f"{'ratio sklearn / ours':28s} {sk_fit / fit_s:9.2f} {sk_pred / pred_s:13.2f}")
    print(
        f"\ntargets: fit <= 1 s ({'met' if fit_s <= 1 else 'missed'}), "
        f"predict <= 5 ms ({'met' if pred_s <= 5e-3 else 'missed'})"
    )


if __name__ == "__main__":
    main()
