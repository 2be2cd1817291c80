"""The arithmetic of one gradient update of each algorithm at each task's sizes, and its floor.

Counts the f32 floating-point operations (a multiply-add is two) of the matrix products and of the
coordinate-variant sweep that one `agent.update` performs, at batch 256, 256-256 networks and 20 bins
(the paper's defaults), from the passes each algorithm makes (learn/src/algos/*.rs):

- a forward pass of a network with weights W is 2·B·|W|; a training pass (forward, backward, weight
  gradients, no input gradient) 3·2·B·|W| − 2·B·|W₀|; a pass to the input gradient only 2·2·B·|W|;
- a critic on the B·M·N coordinate variants (learn/src/nn/coordinate_variants.rs): its first layer on
  the B base actions, the sweep's product W₂·[h(ã) | w_m ⊙ active] over B·(1 + M) columns, and per
  (state, dimension) N steps and E switching units, each 2·h₂ multiply-adds;
- TD3's actor and QPC's, D3PC-CA's and TD3-DQ's continuous actors train every second update.

    python benches/update_flops.py [--switching E] [--peak 97.4]

E, the first-layer units that switch per (state, dimension) across the bins, is by default the
count on the grid's trained critics (`cargo run --release -p d2pc-learn --example sweep_events --
<run_dir>...`, the first critic at 256 states of the second half of its replay buffer): Walker2d
SD2PC 24.1, Ant SD2PC 29.9, Humanoid SD2PC 3.3, HalfCheetah 13.9 (its SAC critic, no decomposed
HalfCheetah run having finished when this was measured); Hopper, which has no grid run, takes the
23.3 of the trained Ant SAC critic of learn/tests/data (`cargo test --release -p d2pc-learn --test
coordinate_variants trained -- --nocapture`). `--switching 23.3` sets one E for every task.
`--peak` is the GEMM rate in GFLOP/s that `cargo bench --bench mlp` prints, which turns the count
into a floor in milliseconds.
"""

import argparse

B, H, N = 256, 256, 20
TASKS = {"hopper": (11, 3), "walker2d": (17, 6), "half_cheetah": (17, 6), "ant": (105, 8), "humanoid": (348, 17)}
SWITCHING = {"hopper": 23.3, "walker2d": 24.1, "half_cheetah": 13.9, "ant": 29.9, "humanoid": 3.3}
ALGOS = ["sac", "td3", "sd2pc", "d3pc", "qpc", "d3pc_ca", "td3_dq"]


def net(inputs, outputs):
    return [inputs * H, H * H, H * outputs]


def forward(w):
    return 2 * B * sum(w)


def train(w):
    return 3 * forward(w) - 2 * B * w[0]


def to_input(w):
    return 2 * forward(w)


def actor_step(mu, q):
    """A deterministic actor's step through one critic, every second update."""
    return 0.5 * (forward(mu) + to_input(q) + train(mu) - forward(mu))


def account(algo, s, m, switching):
    """(dense, sweep product, sweep loops) FLOPs of one update."""
    q = net(s + m, 1)
    dense = 2 * forward(q) + 2 * train(q)  # target critics at s', both critics trained
    variants = (0.0, 0.0, 0.0)
    if algo not in ("sac", "td3"):
        first = 2 * B * q[0]
        product = 2 * B * (1 + m) * H * H
        loops = B * m * (N + switching) * 4 * H
        variants = (2 * first, 2 * product, 2 * loops)  # min over the twin critics
    if algo == "sac":
        pi = net(s, 2 * m)
        dense += forward(pi) + forward(pi) + 2 * to_input(q) + train(pi) - forward(pi)
    elif algo == "td3":
        mu = net(s, m)
        dense += forward(mu) + actor_step(mu, q)
    elif algo == "sd2pc":
        pi = net(s, m * N)
        dense += forward(pi) + train(pi)
    else:
        qd, mu = net(s, m * N), net(s, m)
        dense += train(qd) + (forward(qd) if algo != "td3_dq" else forward(mu))
        if algo == "qpc":
            dense += forward(mu) + 2 * forward(q)  # the second target, from μ_p'
        if algo in ("qpc", "d3pc_ca", "td3_dq"):
            dense += actor_step(mu, q)
    return dense + variants[0], variants[1], variants[2]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--switching", type=float, default=None, help="one E for every task")
    parser.add_argument("--peak", type=float, default=97.4)
    args = parser.parse_args()
    print("| task | algorithm | dense MFLOP | sweep product MFLOP | sweep loops MFLOP | total MFLOP | floor ms | arithmetic × SAC's |")
    print("| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: |")
    for task, (s, m) in TASKS.items():
        switching = SWITCHING[task] if args.switching is None else args.switching
        sac = sum(account("sac", s, m, switching))
        for algo in ALGOS:
            d, p, l = account(algo, s, m, switching)
            total = d + p + l
            print(f"| {task} | {algo} | {d / 1e6:.0f} | {p / 1e6:.0f} | {l / 1e6:.0f} | {total / 1e6:.0f} | {total / args.peak / 1e6:.1f} | {total / sac:.2f} |")


if __name__ == "__main__":
    main()
