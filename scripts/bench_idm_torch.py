#!/usr/bin/env python3
"""The PyTorch peer of `cargo bench -p fabco-learning --bench idm_train_step`.

Same steps: the paper's IDM MLP 18-256-1024-2048-1024-256-6 and the policy MLP 12-256-128-6,
ReLU hidden layers, sigmoid output, Adam (lr 1e-3), L1 loss, batch 256, random data in [0, 1];
and the feasibility forward pass (the IDM 18-... and the FDM 12-... at the paper's widths over
50 and 500 rows, no gradients). CPU with 2 threads.
Usage: python3 scripts/bench_idm_torch.py [--models idm,policy,feasibility] [--steps N]
       [--threads 2] [--hidden 256,1024,2048,1024,256] [--device cpu|cuda]
"""
import argparse
import time

import torch


def mlp(widths):
    layers = []
    for i in range(len(widths) - 1):
        layers.append(torch.nn.Linear(widths[i], widths[i + 1]))
        layers.append(torch.nn.ReLU() if i < len(widths) - 2 else torch.nn.Sigmoid())
    return torch.nn.Sequential(*layers)


def train_steps_per_sec(widths, steps, warmup, device="cpu"):
    net = mlp(widths).to(device)
    opt = torch.optim.Adam(net.parameters(), lr=1e-3)
    loss_fn = torch.nn.L1Loss()
    n = warmup + steps
    xs = torch.rand(n, 256, widths[0], device=device)
    ys = torch.rand(n, 256, widths[-1], device=device)

    def step(i):
        opt.zero_grad()
        loss = loss_fn(net(xs[i]), ys[i])
        loss.backward()
        opt.step()
        return loss

    for i in range(warmup):
        step(i)
    t0 = time.perf_counter()
    for i in range(warmup, n):
        loss = step(i)
    loss.item()
    dt = time.perf_counter() - t0
    params = sum(p.numel() for p in net.parameters())
    return steps / dt, params


def feasibility_pass_ms(hidden, rows):
    nets = [(mlp([18] + hidden + [6]), torch.rand(rows, 18)), (mlp([12] + hidden + [6]), torch.rand(rows, 12))]
    times = []
    with torch.no_grad():
        for k in range(23):
            t0 = time.perf_counter()
            for net, x in nets:
                net(x).tolist()
            if k >= 3:
                times.append((time.perf_counter() - t0) * 1e3)
    times.sort()
    return times[len(times) // 2]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--models", default="idm,policy,feasibility")
    ap.add_argument("--steps", type=int, default=None)
    ap.add_argument("--warmup", type=int, default=3)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--hidden", default="256,1024,2048,1024,256")
    ap.add_argument("--device", default="cpu", help="cpu, or cuda (the GPU check)")
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    torch.manual_seed(0)
    hidden = [int(h) for h in args.hidden.split(",")]
    for model in args.models.split(","):
        if model == "feasibility":
            for rows in (50, 500):
                ms = feasibility_pass_ms(hidden, rows)
                print(f"feasibility_pass/torch/{rows}: {ms:.2f} ms (IDM + FDM forward, widths {hidden})")
            continue
        widths = {"idm": [18] + hidden + [6], "policy": [12, 256, 128, 6]}[model]
        steps = args.steps or (20 if model == "idm" else 200)
        sps, params = train_steps_per_sec(widths, steps, args.warmup, args.device)
        print(f"{model} {'-'.join(map(str, widths))} ({params} parameters), batch 256, Adam, L1")
        where = torch.cuda.get_device_name() if args.device == "cuda" else f"cpu, {args.threads} threads"
        print(f"{model}_train_step/torch {torch.__version__} {where}: {sps:.2f} steps/s over {steps} steps")


if __name__ == "__main__":
    main()
