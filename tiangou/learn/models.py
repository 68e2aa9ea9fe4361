"""Actor and critic networks beyond the MLP: a DDPM actor and a Transformer actor-critic, as rsl-rl models.

Both are subclasses of rsl-rl's :class:`~rsl_rl.models.MLPModel` that replace its ``mlp`` (the map
from the normalised observation latent to the distribution's input) by another network, so that
everything else of rsl-rl works unchanged: the observation normaliser, the Gaussian head and its
log-probabilities, PPO's update, checkpoints (``actor_state_dict``), and the TorchScript/ONNX
export wrappers (``as_jit``/``as_onnx`` copy ``obs_normalizer``, ``mlp`` and the deterministic head).
They are selected by ``class_name`` in rsl-rl's ``train_cfg`` (:func:`tiangou.learn.rsl_config.train_cfg`
writes it from ``ppo.arch``), so the train, BO and compare flows use them without change.

**DDPM actor** (:class:`DDPMModel`, ``ppo.arch: ddpm``). The action is produced by K steps of the
DDPM reverse process (Ho et al. 2020) conditioned on the observation ``s``:

    x_K = 0,   x̂_0 = f_θ(x_k, e(k), s),   x_{k-1} = c1_k · x̂_0 + c2_k · x_k   (k = K … 1),
    c1_k = sqrt(ᾱ_{k-1}) β_k / (1 − ᾱ_k),   c2_k = sqrt(α_k) (1 − ᾱ_{k-1}) / (1 − ᾱ_k),

the posterior mean μ̃_k(x_k, x̂_0) of q(x_{k-1} | x_k, x_0) with the denoiser f_θ (an MLP of
``actor_hidden_dims`` over [s, x_k, e(k)], e a sinusoidal step embedding) predicting x_0, on the
cosine schedule ᾱ_k (Nichol & Dhariwal 2021). The policy is Gaussian around the chain's output
x_0 (rsl-rl's ``GaussianDistribution`` with its learned std): the last reverse step's noise is
the exploration noise, and every earlier step runs at its mean. *Why this formulation:* PPO needs
log π(a|s) of the stored action, recomputed in the update. Sampling the intermediate steps
stochastically would make π a marginal over the whole chain, whose likelihood is intractable; the
formulation that keeps it (DPPO, Ren et al. 2024) treats every denoising step as an action and
stores K intermediate samples per env step, which rsl-rl's storage and PPO do not do. Here the
likelihood is exact and PPO unchanged, the policy gradient flows back through all K denoising
steps (K denoiser passes per action and K in the backward pass: the DDPM's cost), and the chain
starts from the prior's mean, so x_0 is a deterministic function of s (the export is a fixed
unrolled loop). *Why x_0-prediction:* with ε-prediction the update multiplies by 1/sqrt(α_k),
31× at the noisiest step for K = 10 on the cosine schedule, and PPO's early updates blow up
through the chain; c1 and c2 are both in [0, 1]. The critic of the DDPM actor-critic is an MLP.

**Transformer actor-critic** (:class:`TransformerModel`, ``ppo.arch: transformer``). Its input is
the env's ``policy_history`` group (the last H policy observations, oldest first, flattened; see
:mod:`tiangou.sim.history`), cut into H tokens of ``token_dim`` features. Tokens are embedded by a
linear layer plus a learned position embedding; any further observation groups (the critic's
privileged ``critic`` group) form one extra token with its own embedding. ``layers`` pre-norm
encoder blocks (multi-head self-attention written with plain matrix products, so TorchScript and
ONNX export it without special operators; a GELU feed-forward block) are followed by a layer norm,
the newest observation's token (``pooling: last``) or the mean of all tokens (``mean``), and a
linear head. The actor and the critic are both Transformers (separate weights).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import torch
from rsl_rl.models import MLPModel
from rsl_rl.modules import MLP
from tensordict import TensorDict
from torch import nn

__all__ = ["DDPMModel", "DenoisingChain", "HistoryTransformer", "TransformerModel", "cosine_schedule"]


def cosine_schedule(steps: int, s: float = 0.008, max_beta: float = 0.999) -> torch.Tensor:
    """β_1 … β_K of the cosine schedule: ᾱ(k) = cos²((k/K + s)/(1 + s) · π/2), β_k = 1 − ᾱ_k/ᾱ_{k−1}."""
    k = torch.arange(steps + 1, dtype=torch.float64)
    abar = torch.cos((k / steps + s) / (1 + s) * math.pi / 2) ** 2
    return (1 - abar[1:] / abar[:-1]).clamp(max=max_beta)


def linear_schedule(steps: int, beta_start: float = 1e-4, beta_end: float = 0.02) -> torch.Tensor:
    """Ho et al.'s linear schedule rescaled to K steps (β scaled by 1000/K, as for a 1000-step chain)."""
    scale = 1000.0 / steps
    return torch.linspace(beta_start * scale, min(beta_end * scale, 0.999), steps, dtype=torch.float64)


def step_embedding(steps: int, dim: int) -> torch.Tensor:
    """Sinusoidal embeddings of k = 0 … K−1, shape (K, dim) (dim even)."""
    half = dim // 2
    freqs = torch.exp(-math.log(10_000.0) * torch.arange(half, dtype=torch.float64) / max(half, 1))
    args = torch.arange(steps, dtype=torch.float64)[:, None] * freqs[None]
    return torch.cat([torch.sin(args), torch.cos(args)], dim=1)


class DenoisingChain(nn.Module):
    """latent (B, cond_dim) → x_0 (B, out_dim) by K reverse steps from x_K = 0 (see the module docstring)."""

    if TYPE_CHECKING:  # buffers (register_buffer), one row per step; for the type checker only: TorchScript
        # reads class annotations and cannot resolve these postponed ones
        c1: torch.Tensor
        c2: torch.Tensor
        embedding: torch.Tensor

    def __init__(self, cond_dim: int, out_dim: int, hidden_dims: list[int], activation: str, steps: int,
                 schedule: str = "cosine", embedding_dim: int = 16):
        super().__init__()
        if steps < 1:
            raise ValueError("DDPM steps must be at least 1")
        betas = cosine_schedule(steps) if schedule == "cosine" else linear_schedule(steps)
        alphas = 1 - betas
        abar = torch.cumprod(alphas, 0)
        abar_prev = torch.cat([torch.ones(1, dtype=torch.float64), abar[:-1]])
        self.steps, self.out_dim = int(steps), int(out_dim)
        # index k-1 holds step k; step 1's c1 is 1 and c2 is 0: the last step returns the prediction
        self.register_buffer("c1", (abar_prev.sqrt() * betas / (1 - abar)).float())
        self.register_buffer("c2", (alphas.sqrt() * (1 - abar_prev) / (1 - abar)).float())
        self.register_buffer("embedding", step_embedding(steps, embedding_dim).float())
        self.denoiser = MLP(cond_dim + out_dim + embedding_dim, out_dim, hidden_dims, activation)

    def forward(self, cond: torch.Tensor) -> torch.Tensor:
        x = torch.zeros(cond.shape[0], self.out_dim, dtype=cond.dtype, device=cond.device)
        for i in range(self.steps - 1, -1, -1):
            e = self.embedding[i].unsqueeze(0).expand(cond.shape[0], -1)
            x0 = self.denoiser(torch.cat([cond, x, e], dim=-1))
            x = self.c1[i] * x0 + self.c2[i] * x
        return x


class DDPMModel(MLPModel):
    """rsl-rl model whose ``mlp`` is a :class:`DenoisingChain` (``steps`` reverse steps of ``hidden_dims``)."""

    def __init__(self, obs: TensorDict, obs_groups: dict[str, list[str]], obs_set: str, output_dim: int,
                 hidden_dims: tuple[int, ...] | list[int] = (256, 256), activation: str = "relu",
                 obs_normalization: bool = False, distribution_cfg: dict | None = None, steps: int = 10,
                 schedule: str = "cosine", embedding_dim: int = 16) -> None:
        super().__init__(obs, obs_groups, obs_set, output_dim, hidden_dims, activation, obs_normalization,
                         distribution_cfg)
        head_out = self.distribution.input_dim if self.distribution is not None else output_dim
        self.mlp = DenoisingChain(self._get_latent_dim(), head_out, list(hidden_dims), activation, steps, schedule,
                                  embedding_dim)


class _Attention(nn.Module):
    def __init__(self, d_model: int, heads: int):
        super().__init__()
        if d_model % heads:
            raise ValueError(f"transformer d_model {d_model} is not a multiple of heads {heads}")
        self.heads, self.head_dim = heads, d_model // heads
        self.qkv = nn.Linear(d_model, 3 * d_model)
        self.out = nn.Linear(d_model, d_model)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        b, t, d = x.shape
        qkv = self.qkv(x).reshape(b, t, 3, self.heads, self.head_dim).permute(2, 0, 3, 1, 4)
        q, k, v = qkv[0], qkv[1], qkv[2]  # (B, heads, T, head_dim)
        weights = torch.softmax(torch.matmul(q, k.transpose(-2, -1)) / math.sqrt(self.head_dim), dim=-1)
        return self.out(torch.matmul(weights, v).transpose(1, 2).reshape(b, t, d))


class _Block(nn.Module):
    def __init__(self, d_model: int, heads: int, ff_dim: int):
        super().__init__()
        self.norm1, self.norm2 = nn.LayerNorm(d_model), nn.LayerNorm(d_model)
        self.attn = _Attention(d_model, heads)
        self.ff = nn.Sequential(nn.Linear(d_model, ff_dim), nn.GELU(), nn.Linear(ff_dim, d_model))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        x = x + self.attn(self.norm1(x))
        return x + self.ff(self.norm2(x))


class HistoryTransformer(nn.Module):
    """(B, history·token_dim + extra_dim) → (B, out_dim): tokens, encoder blocks, pooled head."""

    def __init__(self, history: int, token_dim: int, extra_dim: int, out_dim: int, d_model: int = 64,
                 heads: int = 4, layers: int = 2, ff_dim: int = 128, pooling: str = "last"):
        super().__init__()
        self.history, self.token_dim, self.extra_dim = int(history), int(token_dim), int(extra_dim)
        self.mean_pool = pooling == "mean"
        self.embed = nn.Linear(token_dim, d_model)
        self.extra = nn.Linear(max(extra_dim, 1), d_model)  # unused (and zero-sized input avoided) without extras
        tokens = history + (1 if extra_dim else 0)
        self.position = nn.Parameter(torch.randn(tokens, d_model) * 0.02)
        self.blocks = nn.ModuleList([_Block(d_model, heads, ff_dim) for _ in range(layers)])
        self.norm = nn.LayerNorm(d_model)
        self.head = nn.Linear(d_model, out_dim)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        b = x.shape[0]
        seq = self.embed(x[:, :self.history * self.token_dim].reshape(b, self.history, self.token_dim))
        if self.extra_dim > 0:
            seq = torch.cat([seq, self.extra(x[:, self.history * self.token_dim:]).unsqueeze(1)], dim=1)
        seq = seq + self.position.unsqueeze(0)
        for block in self.blocks:
            seq = block(seq)
        seq = self.norm(seq)
        pooled = seq.mean(dim=1) if self.mean_pool else seq[:, self.history - 1]
        return self.head(pooled)


class TransformerModel(MLPModel):
    """rsl-rl model whose ``mlp`` is a :class:`HistoryTransformer` over the first group's ``history`` tokens.

    The first observation group of the set (``policy_history``) must hold ``history`` observations
    of equal size; further groups are one extra token.
    """

    def __init__(self, obs: TensorDict, obs_groups: dict[str, list[str]], obs_set: str, output_dim: int,
                 hidden_dims: tuple[int, ...] | list[int] = (), activation: str = "relu",
                 obs_normalization: bool = False, distribution_cfg: dict | None = None, history: int = 8,
                 d_model: int = 64, heads: int = 4, layers: int = 2, ff_dim: int = 128,
                 pooling: str = "last") -> None:
        super().__init__(obs, obs_groups, obs_set, output_dim, [8], activation, obs_normalization, distribution_cfg)
        groups = obs_groups[obs_set]
        first = int(obs[groups[0]].shape[-1])
        if first % history:
            raise ValueError(f"observation group {groups[0]!r} has {first} values, not a multiple of the "
                             f"transformer history {history}")
        head_out = self.distribution.input_dim if self.distribution is not None else output_dim
        self.mlp = HistoryTransformer(history, first // history, self.obs_dim - first, head_out, d_model, heads,
                                      layers, ff_dim, pooling)
        self.history = int(history)
