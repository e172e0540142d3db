#!/usr/bin/env python3
"""The PyTorch peer of `cargo bench -p fabco-learning --bench idm_train_step`.

Same step: IDM MLP 18-256-1024-2048-1024-256-6, ReLU hidden layers, sigmoid output, Adam
(lr 1e-3), L1 loss, batch 256, random data in [0, 1], CPU with 2 threads.
Usage: python3 scripts/bench_idm_torch.py [--steps 20] [--threads 2] [--hidden 256,1024,2048,1024,256]
"""
import argparse
import time

import torch


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--warmup", type=int, default=3)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--hidden", default="256,1024,2048,1024,256")
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    torch.manual_seed(0)
    widths = [18] + [int(h) for h in args.hidden.split(",")] + [6]
    layers = []
    for i in range(len(widths) - 1):
        layers.append(torch.nn.Linear(widths[i], widths[i + 1]))
        layers.append(torch.nn.ReLU() if i < len(widths) - 2 else torch.nn.Sigmoid())
    net = torch.nn.Sequential(*layers)
    opt = torch.optim.Adam(net.parameters(), lr=1e-3)
    loss_fn = torch.nn.L1Loss()
    n = args.warmup + args.steps
    xs = torch.rand(n, 256, 18)
    ys = torch.rand(n, 256, 6)

    def step(i):
        opt.zero_grad()
        loss = loss_fn(net(xs[i]), ys[i])
        loss.backward()
        opt.step()
        return loss

    for i in range(args.warmup):
        step(i)
    t0 = time.perf_counter()
    for i in range(args.warmup, n):
        loss = step(i)
    loss.item()
    dt = time.perf_counter() - t0
    params = sum(p.numel() for p in net.parameters())
    print(f"IDM {'-'.join(map(str, widths))} ({params} parameters), batch 256, Adam, L1")
    print(f"torch {torch.__version__} cpu, {args.threads} threads: {args.steps / dt:.2f} steps/s over {args.steps} steps")


if __name__ == "__main__":
    main()
