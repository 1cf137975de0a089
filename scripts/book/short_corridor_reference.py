# The book's short-corridor experiments (Sutton & Barto, Figures 13.1 and 13.2) as the book's
# authors' reproduction code runs them (ShangtongZhang/reinforcement-learning-an-introduction,
# chapter13/short_corridor.py), written anew in plain Python: theta starts at pi(right) = 0.05,
# updates are made step by step with the current theta, pi is floored at 0.05 (for acting and in
# grad ln pi), gamma = 1. Two changes to that code, both the book's: the step sizes of the book's
# figures (its code has 2e-3, 2e-4, 2e-5), and -1 on every step, the last one too (its code gives
# 0 there, which shifts every return by +1; the book's v*(s0) = -11.6 counts the last step).
#
#   python3 scripts/book/short_corridor_reference.py RUNS FLOOR(1|0) LAST_REWARD > out.txt
#
# scripts/book/short_corridor_reference.csv holds `1000 1 -1`'s numbers (about 6 minutes); the
# reproduction sets pgrad's 100-run curves beside them.
import math, random, sys
def run(alpha, alpha_w, baseline, floor, last_reward, episodes, rng):
    th = [1.47, -1.47]  # h(left), h(right)
    w = 0.0
    def pi():
        m = max(th); e = [math.exp(h - m) for h in th]; s = sum(e); p = [x / s for x in e]
        if floor:
            i = 0 if p[0] < p[1] else 1
            if p[i] < 0.05:
                p = [0.95, 0.95]; p[i] = 0.05
        return p
    out = []
    for _ in range(episodes):
        s = 0; acts = []; rews = []
        while True:
            right = rng.random() <= pi()[1]
            acts.append(1 if right else 0)
            if s in (0, 2):
                s = s + 1 if right else max(0, s - 1)
            else:
                s = s - 1 if right else s + 1
            if s == 3:
                rews.append(last_reward); break
            rews.append(-1.0)
            if len(rews) > 100000: break
        out.append(sum(rews))
        G = [0.0] * len(rews); acc = 0.0
        for t in range(len(rews) - 1, -1, -1):
            acc += rews[t]; G[t] = acc
        for t in range(len(rews)):
            if baseline:
                w += alpha_w * (G[t] - w)
                d = G[t] - w
            else:
                d = G[t]
            p = pi(); a = acts[t]
            for b in range(2):
                th[b] += alpha * d * ((1.0 if b == a else 0.0) - p[b])
    return out
def main():
    runs = int(sys.argv[1]); floor = sys.argv[2] == '1'; last = float(sys.argv[3])
    cases = [('REINFORCE 2^-12', 2**-12, 0, False), ('REINFORCE 2^-13', 2**-13, 0, False),
             ('REINFORCE 2^-14', 2**-14, 0, False), ('with baseline 2^-9 / 2^-6', 2**-9, 2**-6, True)]
    print("figure,curve,alpha_theta,alpha_w,runs,last100_mean,last100_se,first200_mean")
    for name, a, aw, b in cases:
        rng = random.Random(1)
        curves = [run(a, aw, b, floor, last, 1000, rng) for _ in range(runs)]
        mean = [sum(c[e] for c in curves) / runs for e in range(1000)]
        last100 = sum(mean[900:]) / 100; first200 = sum(mean[:200]) / 200
        per = [sum(c[900:]) / 100 for c in curves]
        sd = (sum((x - last100) ** 2 for x in per) / (runs - 1)) ** 0.5
        fig = '13.2' if b else '13.1'
        print(f"{fig},{name},{a!r},{repr(aw) if b else ''},{runs},{last100:.3f},{sd / runs ** 0.5:.3f},{first200:.2f}", flush=True)
main()
