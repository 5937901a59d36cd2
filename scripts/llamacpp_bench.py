"""llama.cpp side of scripts/bench-llm: the same prompt (token ids from our JSON) on
the same GGUF, one thread: load time, prompt evaluation (median of 5 after a
warm-up, wall and CPU), the question's four rotations (prefix reused), one LGBU
belief update (median of 3), 64 generated
tokens, peak RSS. Prints one JSON line."""
import json
import resource
import statistics
import sys
import time

from llama_cpp import Llama

path, ours = sys.argv[1], json.load(open(sys.argv[2]))
t = time.perf_counter()
llm = Llama(model_path=path, n_threads=1, n_threads_batch=1, n_ctx=1024, n_batch=512, verbose=False)
load = time.perf_counter() - t
ids = ours["prompt_ids"]
walls, cpus = [], []
for i in range(6):
    llm.reset()
    t, c = time.perf_counter(), time.process_time()
    llm.eval(ids)
    if i:
        walls.append(time.perf_counter() - t)
        cpus.append(time.process_time() - c)
# One LGBU belief update from scratch (median of 3).
lgbu = []
for _ in range(3):
    llm.reset()
    t = time.perf_counter()
    llm.eval(ours["lgbu_prompt_ids"])
    lgbu.append(time.perf_counter() - t)
# The four rotations of the question, llama-cpp-python reusing the prefix each shares
# with the one before (as its generate() does), as ours does.
llm.reset()
t = time.perf_counter()
for rot in ours["rotation_prompt_ids"]:
    next(iter(llm.generate(rot, temp=0.0, top_k=1, reset=True)))
rotated = time.perf_counter() - t
llm.reset()
gen_ids = ours["gen_prompt_ids"]
t = time.perf_counter()
n = 0
for tok in llm.generate(gen_ids, temp=0.0, top_k=1):
    n += 1
    if n >= 64:
        break
gen = time.perf_counter() - t
print(json.dumps({
    "backend": "llama.cpp (llama-cpp-python)", "model": path, "load_s": load,
    "mcqa_wall_s": statistics.median(walls), "mcqa_cpu_s": statistics.median(cpus),
    "mcqa_4_rotations_wall_s": rotated, "lgbu_wall_s": statistics.median(lgbu),
    "gen_tokens_per_s": n / gen,
    "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
}))
