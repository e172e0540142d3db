import sys, time
t=time.time()
from lerobot.datasets.lerobot_dataset import LeRobotDataset, LeRobotDatasetMetadata
root = sys.argv[1]
ds = LeRobotDataset("fabco/smoke", root=root)
print("loaded in", round(time.time()-t,1), "s:", ds)
print("num_episodes", ds.num_episodes, "num_frames", ds.num_frames, "fps", ds.fps)
item = ds[5]
for k, v in item.items():
    print(k, getattr(v, "shape", None), getattr(v, "dtype", type(v)), v if getattr(v, "numel", lambda: 99)() <= 1 or isinstance(v, str) else "")
print("meta.stats keys", sorted(ds.meta.stats["fabco.feasibility"].keys()))
print("episodes cols", ds.meta.episodes.column_names[:10], "...")
# delta timestamps: previous/next frames around each
ds2 = LeRobotDataset("fabco/smoke", root=root, delta_timestamps={"observation.state": [-0.1, 0.0, 0.1], "action": [0.0]})
it = ds2[10]
print("delta obs.state", tuple(it["observation.state"].shape), "pad", it.get("observation.state_is_pad"))
import torch
dl = torch.utils.data.DataLoader(ds, batch_size=64, shuffle=True)
b = next(iter(dl))
print("batch", {k: tuple(v.shape) for k, v in b.items() if hasattr(v, "shape")})
