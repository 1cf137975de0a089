//! One episode of each learner against the pseudo-code computed by hand (f64, on the host).

use super::*;
use crate::backend::Backend;
use crate::env::Env;
use crate::env::{EnvKind, Step};
use crate::param::{host, AnyPolicy, AnyValue, FourierBasis, FourierValue, LinearSoftmaxPolicy, NoValue};
use rand::SeedableRng;
use std::sync::{Arc, Mutex};

/// A 3-step episode with fixed observations and rewards that records the actions it is given.
struct ScriptedEnv {
    obs: Vec<[f32; 2]>,
    rewards: Vec<f64>,
    /// End by termination (true) or by the time limit (false).
    terminal: bool,
    t: usize,
    actions: Arc<Mutex<Vec<usize>>>,
}

impl Env for ScriptedEnv {
    fn kind(&self) -> EnvKind {
        EnvKind::Cartpole
    }
    fn observation_dim(&self) -> usize {
        2
    }
    fn n_actions(&self) -> usize {
        2
    }
    fn reset(&mut self, _rng: &mut rand::rngs::StdRng) {
        self.t = 0;
    }
    fn step(&mut self, action: usize) -> Step {
        self.actions.lock().expect("lock").push(action);
        let reward = self.rewards[self.t];
        self.t += 1;
        let end = self.t == self.rewards.len();
        Step {
            reward,
            terminated: end && self.terminal,
            truncated: end && !self.terminal,
        }
    }
    fn observe(&self, out: &mut Vec<f32>) {
        out.clear();
        out.extend_from_slice(&self.obs[self.t]);
    }
    fn state(&self) -> Vec<f64> {
        vec![]
    }
    fn set_state(&mut self, _: &[f64]) {}
    fn elapsed_steps(&self) -> usize {
        self.t
    }
}

const OBS: [[f32; 2]; 4] = [[0.2, -0.5], [0.6, 0.1], [-0.3, 0.9], [0.8, -0.7]];
const REWARDS: [f64; 3] = [1.0, 0.5, 2.0];
const THETA0: [f32; 4] = [0.4, -0.3, -0.2, 0.5];
const W0: [f32; 5] = [0.1, -0.2, 0.3, 0.05, -0.15];
const ALPHA_THETA: f64 = 0.05;
const ALPHA_W: f64 = 0.02;
const GAMMA: f64 = 0.9;

fn basis() -> FourierBasis {
    FourierBasis::uncoupled(2, vec![-1.0, -1.0], vec![1.0, 1.0])
}

/// The pseudo-code's quantities in f64.
struct Hand {
    theta: Vec<f64>, // [2 actions × 2]
    w: Vec<f64>,
}

impl Hand {
    fn new() -> Self {
        Hand {
            theta: THETA0.iter().map(|&x| x as f64).collect(),
            w: W0.iter().map(|&x| x as f64).collect(),
        }
    }
    fn phi(s: &[f32; 2]) -> Vec<f64> {
        let mut out = Vec::new();
        basis().features(s, &mut out);
        out.iter().map(|&x| x as f64).collect()
    }
    fn v(&self, s: &[f32; 2]) -> f64 {
        Self::phi(s).iter().zip(&self.w).map(|(a, b)| a * b).sum()
    }
    fn pi(&self, s: &[f32; 2]) -> [f64; 2] {
        let h: Vec<f64> = (0..2)
            .map(|a| self.theta[2 * a] * s[0] as f64 + self.theta[2 * a + 1] * s[1] as f64)
            .collect();
        let m = h[0].max(h[1]);
        let e = [(h[0] - m).exp(), (h[1] - m).exp()];
        [e[0] / (e[0] + e[1]), e[1] / (e[0] + e[1])]
    }
    /// ∇_θ ln π(a|s) = φ(s,a) − Σ_b π(b|s) φ(s,b)
    fn grad_log_pi(&self, s: &[f32; 2], a: usize) -> Vec<f64> {
        let pi = self.pi(s);
        let mut g = vec![0.0; 4];
        for b in 0..2 {
            for j in 0..2 {
                g[2 * b + j] = ((a == b) as u8 as f64 - pi[b]) * s[j] as f64;
            }
        }
        g
    }
}

/// Every test runs on both CPU backends.
const BACKENDS: [Backend; 2] = [Backend::Ndarray, Backend::Flex];

fn agent(backend: Backend) -> Agent {
    let dev = backend.train_device();
    let policy = LinearSoftmaxPolicy::from_theta(THETA0.to_vec(), 2, 2, false, &dev);
    let value = FourierValue::from_w(W0.to_vec(), basis(), &dev);
    Agent::one(
        AnyPolicy::Linear(policy),
        AnyValue::Fourier(value),
        OptimizerKind::Sgd,
        ALPHA_THETA,
        ALPHA_W,
        &dev,
    )
}

fn run(learner: &mut dyn Learner, terminal: bool) -> (Vec<usize>, Vec<f64>, Vec<f64>, EpisodeStats) {
    let results: Vec<_> = BACKENDS.iter().map(|&b| run_on(b, learner, terminal)).collect();
    // The backends agree with each other to rounding (each is checked against the pseudo-code).
    assert_eq!(results[0].0, results[1].0, "actions differ between backends");
    for (g, e) in results[0].1.iter().zip(&results[1].1) {
        assert!((g - e).abs() < 1e-6, "ndarray {g} vs flex {e}");
    }
    results.into_iter().next().expect("two backends")
}

/// A lane on the scripted episode, and the actions it will be given.
fn scripted_lane(terminal: bool) -> (Lane, Arc<Mutex<Vec<usize>>>) {
    let actions = Arc::new(Mutex::new(Vec::new()));
    let env = ScriptedEnv {
        obs: OBS.to_vec(),
        rewards: REWARDS.to_vec(),
        terminal,
        t: 0,
        actions: actions.clone(),
    };
    let lane =
        Lane::new(0, 0, 0, Box::new(env), GAMMA, Behaviour::default()).with_rng(rand::rngs::StdRng::seed_from_u64(11));
    (lane, actions)
}

fn run_on(
    backend: Backend,
    learner: &mut dyn Learner,
    terminal: bool,
) -> (Vec<usize>, Vec<f64>, Vec<f64>, EpisodeStats) {
    let (mut lane, actions) = scripted_lane(terminal);
    let mut agent = agent(backend);
    let stats = lanes::episode(learner, &mut agent, &mut lane);
    let Some((AnyPolicy::Linear(policy), AnyValue::Fourier(value))) = agent.modules() else {
        panic!("a linear agent alone");
    };
    let theta = host(policy.theta.val()).into_iter().map(|x| x as f64).collect();
    let w = host(value.w.val()).into_iter().map(|x| x as f64).collect();
    let actions = actions.lock().expect("lock").clone();
    (actions, theta, w, stats)
}

fn assert_close(got: &[f64], expected: &[f64], what: &str) {
    assert_eq!(got.len(), expected.len());
    for (i, (g, e)) in got.iter().zip(expected).enumerate() {
        assert!(
            (g - e).abs() < 2e-6,
            "{what}[{i}]: Burn {g} vs pseudo-code {e}\n  got {got:?}\n  expected {expected:?}"
        );
    }
}

fn reinforce(update: UpdateMode, truncation: Truncation, gamma_t: bool) -> Reinforce {
    Reinforce {
        baseline: true,
        update,
        truncation,
        gamma_t,
        shifted_return: false,
        pad_to: None,
    }
}

/// Algorithm 1, by hand, for the actions the learner took.
fn hand_reinforce(actions: &[usize], update: UpdateMode, bootstrap: bool, gamma_t: bool) -> Hand {
    let b = if bootstrap { Hand::new().v(&OBS[3]) } else { 0.0 };
    hand_reinforce_with(actions, update, &returns(&REWARDS, GAMMA, b), gamma_t)
}

/// Algorithm 1 by hand with the returns `g`.
fn hand_reinforce_with(actions: &[usize], update: UpdateMode, g: &[f64], gamma_t: bool) -> Hand {
    let mut hand = Hand::new();
    let start = Hand::new();
    for t in 0..3 {
        // step mode: δ and ∇ at the current parameters; episode mode: at the episode's start
        let at = if update == UpdateMode::Step { &hand } else { &start };
        let delta = g[t] - at.v(&OBS[t]);
        let phi = Hand::phi(&OBS[t]);
        let glp = at.grad_log_pi(&OBS[t], actions[t]);
        let i = if gamma_t { GAMMA.powi(t as i32) } else { 1.0 };
        for (wk, pk) in hand.w.iter_mut().zip(&phi) {
            *wk += ALPHA_W * delta * pk;
        }
        for (tk, gk) in hand.theta.iter_mut().zip(&glp) {
            *tk += ALPHA_THETA * i * delta * gk;
        }
    }
    hand
}

/// The study's return on a hand-made 3-step episode: r = (1, 2, 4), γ = 0.5, so
/// G_0 = γ^{−1}·2 + γ^0·4 = 8, G_1 = γ^{−2}·4 = 16, G_2 = 0 (the book's: 3, 4, 4).
#[test]
fn the_shifted_return_of_a_three_step_episode() {
    assert_eq!(shifted_returns(&[1.0, 2.0, 4.0], 0.5), vec![8.0, 16.0, 0.0]);
    assert_eq!(shifted_returns(&[], 0.5), Vec::<f64>::new());
    assert_eq!(returns(&[1.0, 2.0, 4.0], 0.5, 0.0), vec![3.0, 4.0, 4.0]);
}

/// The study's cosine cycle at n = 0, T_max/2, T_max and 2·T_max.
#[test]
fn the_cosine_cycle_at_its_landmarks() {
    assert_eq!(cosine_scale(0, 500), 1.0);
    assert_eq!(cosine_scale(250, 500), 0.5);
    assert_eq!(cosine_scale(500, 500), 0.0);
    assert_eq!(cosine_scale(1000, 500), 1.0);
    assert!((cosine_scale(125, 500) - (1.0 + 0.5f64.sqrt()) / 2.0).abs() < 1e-15);
}

#[test]
fn returns_of_a_three_step_episode() {
    assert_eq!(returns(&[1.0, 2.0, 3.0], 0.5, 0.0), vec![2.75, 3.5, 3.0]);
    // a truncated episode bootstraps: G_t += γ^{T−t} v̂(S_T)
    assert_eq!(returns(&[1.0, 2.0, 3.0], 0.5, 4.0), vec![3.25, 4.5, 5.0]);
}

#[test]
fn reinforce_step_update_equals_the_pseudo_code() {
    for terminal in [true, false] {
        let (actions, theta, w, stats) = run(&mut reinforce(UpdateMode::Step, Truncation::Bootstrap, true), terminal);
        // a time-limit cut bootstraps; a terminal state does not
        let hand = hand_reinforce(&actions, UpdateMode::Step, !terminal, true);
        assert_close(&theta, &hand.theta, "θ");
        assert_close(&w, &hand.w, "w");
        assert_eq!(
            (stats.terminated, stats.truncated, stats.length),
            (terminal, !terminal, 3)
        );
        assert_eq!(stats.episode_return, 3.5);
    }
}

#[test]
fn reinforce_episode_update_is_the_sum_at_the_episode_parameters() {
    for terminal in [true, false] {
        let (actions, theta, w, _) = run(
            &mut reinforce(UpdateMode::Episode, Truncation::Bootstrap, true),
            terminal,
        );
        let hand = hand_reinforce(&actions, UpdateMode::Episode, !terminal, true);
        assert_close(&theta, &hand.theta, "θ");
        assert_close(&w, &hand.w, "w");
    }
}

#[test]
fn reinforce_ignore_truncation_and_no_gamma_t() {
    let (actions, theta, w, _) = run(&mut reinforce(UpdateMode::Step, Truncation::Ignore, false), false);
    let hand = hand_reinforce(&actions, UpdateMode::Step, false, false);
    assert_close(&theta, &hand.theta, "θ");
    assert_close(&w, &hand.w, "w");
    // and it really differs from the bootstrapped, γ^t-weighted update
    let other = hand_reinforce(&actions, UpdateMode::Step, true, true);
    assert!((other.theta[0] - hand.theta[0]).abs() > 1e-4);
}

/// Algorithm 2, by hand, for the actions the learner took; `critic` = −1 flips the w update, and
/// `logit` puts the gradient of the taken action's logit, φ(S, A), where ∇ln π stands.
fn hand_actor_critic_with(actions: &[usize], terminal: bool, critic: f64, logit: bool) -> Hand {
    let mut hand = Hand::new();
    let mut i = 1.0;
    for t in 0..3 {
        let last = t == 2;
        // v̂(S') = 0 only when S' is terminal
        let v_next = if last && terminal { 0.0 } else { hand.v(&OBS[t + 1]) };
        let delta = REWARDS[t] + GAMMA * v_next - hand.v(&OBS[t]);
        let phi = Hand::phi(&OBS[t]);
        let glp = if logit {
            let mut g = vec![0.0; 4];
            for j in 0..2 {
                g[2 * actions[t] + j] = OBS[t][j] as f64;
            }
            g
        } else {
            hand.grad_log_pi(&OBS[t], actions[t])
        };
        for (wk, pk) in hand.w.iter_mut().zip(&phi) {
            *wk += critic * ALPHA_W * delta * pk;
        }
        for (tk, gk) in hand.theta.iter_mut().zip(&glp) {
            *tk += ALPHA_THETA * i * delta * gk;
        }
        i *= GAMMA;
    }
    hand
}

fn hand_actor_critic(actions: &[usize], terminal: bool, critic: f64) -> Hand {
    hand_actor_critic_with(actions, terminal, critic, false)
}

#[test]
fn actor_critic_equals_the_pseudo_code_and_bootstraps_only_on_truncation() {
    for terminal in [true, false] {
        let (actions, theta, w, stats) = run(&mut ActorCritic::default(), terminal);
        let hand = hand_actor_critic(&actions, terminal, 1.0);
        assert_close(&theta, &hand.theta, "θ");
        assert_close(&w, &hand.w, "w");
        assert_eq!(stats.length, 3);
    }
}

/// The study's return switched on alone: Algorithm 1 with G_t replaced by the shifted sum.
#[test]
fn reinforce_with_the_shifted_return_is_algorithm_1_with_that_return() {
    for update in [UpdateMode::Step, UpdateMode::Episode] {
        let mut learner = Reinforce {
            shifted_return: true,
            ..reinforce(update, Truncation::Ignore, true)
        };
        let (actions, theta, w, _) = run(&mut learner, false);
        let hand = hand_reinforce_with(&actions, update, &shifted_returns(&REWARDS, GAMMA), true);
        assert_close(&theta, &hand.theta, "θ");
        assert_close(&w, &hand.w, "w");
        let book = hand_reinforce(&actions, update, false, true);
        assert!((book.w[0] - hand.w[0]).abs() > 1e-4, "the return must matter");
    }
}

/// The study's critic: w ← w − α_w δ ∇v̂(S, w); the actor as in Algorithm 2 with that δ.
#[test]
fn actor_critic_with_the_flipped_critic_moves_w_away_from_its_target() {
    let (actions, theta, w, _) = run(&mut ActorCritic { flipped_critic: true }, true);
    let hand = hand_actor_critic(&actions, true, -1.0);
    assert_close(&theta, &hand.theta, "θ");
    assert_close(&w, &hand.w, "w");
    let book = hand_actor_critic(&actions, true, 1.0);
    assert!((book.w[0] - hand.w[0]).abs() > 1e-4, "the sign must matter");
}

/// The study's linear policy: θ_A ← θ_A + α_θ I δ x(S) for the taken action A only (the
/// gradient of its logit), every other row unchanged.
#[test]
fn the_logit_ascent_update_raises_only_the_taken_actions_logit() {
    for backend in BACKENDS {
        let (mut lane, actions) = scripted_lane(true);
        let mut agent = agent(backend).with_logit_ascent(true);
        lanes::episode(&mut ActorCritic::default(), &mut agent, &mut lane);
        let Some((AnyPolicy::Linear(policy), AnyValue::Fourier(value))) = agent.modules() else {
            panic!("a linear agent alone");
        };
        let theta: Vec<f64> = host(policy.theta.val()).into_iter().map(|x| x as f64).collect();
        let w: Vec<f64> = host(value.w.val()).into_iter().map(|x| x as f64).collect();
        let actions = actions.lock().expect("lock").clone();
        let hand = hand_actor_critic_with(&actions, true, 1.0, true);
        assert_close(&theta, &hand.theta, "θ");
        assert_close(&w, &hand.w, "w");
        let book = hand_actor_critic(&actions, true, 1.0);
        assert!((book.theta[0] - hand.theta[0]).abs() > 1e-5 || (book.theta[2] - hand.theta[2]).abs() > 1e-5);
    }
}

#[test]
fn logged_losses_and_non_greedy_fraction_match_a_hand_computation() {
    let (actions, _, _, stats) = run(&mut reinforce(UpdateMode::Episode, Truncation::Ignore, true), true);
    let hand = Hand::new();
    let g = returns(&REWARDS, GAMMA, 0.0);
    let (mut pl, mut vl, mut non_greedy) = (0.0, 0.0, 0);
    for t in 0..3 {
        let delta = g[t] - hand.v(&OBS[t]);
        let pi = hand.pi(&OBS[t]);
        pl += -GAMMA.powi(t as i32) * delta * pi[actions[t]].ln();
        vl += 0.5 * delta * delta;
        non_greedy += (pi[actions[t]] < pi[1 - actions[t]]) as usize;
    }
    assert!(
        (stats.policy_loss - pl / 3.0).abs() < 1e-5,
        "{} vs {}",
        stats.policy_loss,
        pl / 3.0
    );
    assert!((stats.value_loss.expect("a value") - vl / 3.0).abs() < 1e-5);
    assert_eq!(stats.non_greedy_fraction, non_greedy as f64 / 3.0);
}

/// The book's box before Algorithm 1, by hand: θ ← θ + α_θ γ^t G ∇ln π(A_t|S_t, θ), with no w
/// at all; the episode's stats have no value loss.
#[test]
fn reinforce_without_baseline_equals_the_box_by_hand() {
    for backend in BACKENDS {
        for update in [UpdateMode::Step, UpdateMode::Episode] {
            let dev = backend.train_device();
            let (mut lane, actions) = scripted_lane(true);
            let policy = LinearSoftmaxPolicy::from_theta(THETA0.to_vec(), 2, 2, false, &dev);
            let mut agent = Agent::one(
                AnyPolicy::Linear(policy),
                AnyValue::None(NoValue { obs_dim: 2 }),
                OptimizerKind::Sgd,
                ALPHA_THETA,
                0.0,
                &dev,
            );
            let mut learner = Reinforce {
                baseline: false,
                ..reinforce(update, Truncation::Ignore, true)
            };
            let stats = lanes::episode(&mut learner, &mut agent, &mut lane);
            let Some((AnyPolicy::Linear(policy), AnyValue::None(_))) = agent.modules() else {
                panic!("a linear policy without a value");
            };
            let theta: Vec<f64> = host(policy.theta.val()).into_iter().map(|x| x as f64).collect();
            let actions = actions.lock().expect("lock").clone();
            let g = returns(&REWARDS, GAMMA, 0.0);
            let (mut hand, start) = (Hand::new(), Hand::new());
            let mut policy_loss = 0.0;
            for t in 0..3 {
                let at = if update == UpdateMode::Step { &hand } else { &start };
                let glp = at.grad_log_pi(&OBS[t], actions[t]);
                policy_loss += -GAMMA.powi(t as i32) * g[t] * start.pi(&OBS[t])[actions[t]].ln();
                let step: Vec<f64> = glp
                    .iter()
                    .map(|gk| ALPHA_THETA * GAMMA.powi(t as i32) * g[t] * gk)
                    .collect();
                hand.theta.iter_mut().zip(step).for_each(|(tk, s)| *tk += s);
            }
            assert_close(&theta, &hand.theta, "θ");
            assert_eq!(stats.value_loss, None, "no value, no value loss");
            if update == UpdateMode::Episode {
                assert!((stats.policy_loss - policy_loss / 3.0).abs() < 1e-5);
            }
            // With the baseline the same episode moves θ otherwise.
            let with = hand_reinforce(&actions, update, false, true);
            assert!((with.theta[0] - hand.theta[0]).abs() > 1e-4, "the baseline must matter");
        }
    }
}
