"""Continue GCS-Bridging on the saved Table I map until q1 and q2 join q0's component (targeted, budgeted)."""
import sys, time
import numpy as np
from gcsbridge.bench.gcs import load_gcs_map, save_gcs_map
from gcsbridge.bench.bridging import QUICK_IRIS_ZO
from gcsbridge.bridging import BinaryInflationOptions, GcsBridgingOptions, gcs_bridging
from gcsbridge.graph import RegionGraph
from gcsbridge.iris.registry import make_inflator
from gcsbridge.scenes import bimanual_shelves_scene, make_checker

src, dst, budget = sys.argv[1], sys.argv[2], float(sys.argv[3])
m = load_gcs_map(src)
scene = bimanual_shelves_scene()
checker = make_checker(scene)
inflator = make_inflator("iris_zo", checker, **dict(QUICK_IRIS_ZO))
graph = RegionGraph(m.regions)
W = m.waypoints
rng = np.random.default_rng(int(sys.argv[4]) if len(sys.argv) > 4 else 1)
log = dict(m.meta)
steps = []
for k in (1, 2):
    ids = graph.ids()
    a = graph.regions_containing(W[0]); b = graph.regions_containing(W[k])
    if any(graph.connected(i, j) for i in a for j in b):
        steps.append(f"q0-q{k}: already connected")
        continue
    t0 = time.perf_counter(); c0 = time.process_time()
    res = gcs_bridging(graph, checker, inflator, strategy="rrtc", rng=rng, executor="serial", start=W[0],
                       goal=W[k],
                       options=GcsBridgingOptions(binary_inflation=BinaryInflationOptions(batch_size=8),
                                                  max_time=budget, stop_when_start_goal_connected=True))
    graph = res.graph
    steps.append(f"q0-q{k}: {res.status.value}, {len(graph)} regions, {graph.num_components} components, "
                 f"ORI {res.iterations.outer},{res.iterations.rrt},{res.iterations.inflation}, "
                 f"{time.perf_counter()-t0:.0f} s wall, {time.process_time()-c0:.0f} s CPU")
    print(steps[-1], flush=True)
ids = graph.ids(); index = {i: n for n, i in enumerate(ids)}
log["continued"] = steps
log["command_continue"] = " ".join(sys.argv)
save_gcs_map(dst, [graph.region(i) for i in ids], [(index[i], index[j]) for i, j in graph.edges()], W,
             velocity_lower=m.velocity_lower, velocity_upper=m.velocity_upper, meta=log)
print("saved", dst, len(ids), "regions", graph.num_components, "components")
