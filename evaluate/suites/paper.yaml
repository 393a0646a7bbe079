# The paper's scenarios (Kanazawa, Sato, Morita, section 3; see shared/paper): every entry fixes the
# parameters the paper varies and leaves the rest to the level seed at difficulty 0.5.
#   step_approach        (a/d) a 0.30 m step up at approach 0-60 deg in 5 deg steps, its right side met
#                        first as in the paper's Fig. 5; the paper climbed at 45 deg and fell at 50 deg.
#   corridor_wall        (b) turning close to a wall in a narrow corridor (no step inside); the paper saw
#                        no flipper-wall contact (count them: flipper_collisions).
#   slope_side           (c) slopes of 10-35 deg approached from the side; the paper climbed 30 deg.
#                        approach_deg 80, the slope family's maximum: at 90 the robot would drive along
#                        the ramp's foot line and never enter it; at 80 its roll on the ramp is
#                        atan(tan(i) sin 80 deg), 98 % of the incline.
#   irregular_side_steps (d) a field of irregular blocks (random_steps) of growing height, the block grid
#                        turned 45 deg (the family's maximum) against the heading.
# Seed rule: level_seed = 2**31 + 900_000 + 1_000 * scenario_index + k (test split).
name: paper
description: "The paper's tasks: 0.30 m step at 0-60 deg, turning beside walls, side slopes 10-35 deg, irregular steps."
split: test
bucket_edges: [0.0, 1.0]
entries:
  - {id: step_h0.30_a00, env_id: CrawlerStep-v0, difficulty: 0.5, level_seed: 2148383648, terrain: {height_m: 0.3, approach_deg: 0.0, side: right}, tags: [step_approach]}
  - {id: step_h0.30_a05, env_id: CrawlerStep-v0, difficulty: 0.5, level_seed: 2148383649, terrain: {height_m: 0.3, approach_deg: 5.0, side: right}, tags: [step_approach]}
  - {id: step_h0.30_a10, env_id: CrawlerStep-v0, difficulty: 0.5, level_seed: 2148383650, terrain: {height_m: 0.3, approach_deg: 10.0, side: right}, tags: [step_approach]}
  - {id: step_h0.30_a15, env_id: CrawlerStep-v0, difficulty: 0.5, level_seed: 2148383651, terrain: {height_m: 0.3, approach_deg: 15.0, side: right}, tags: [step_approach]}
  - {id: step_h0.30_a20, env_id: CrawlerStep-v0, difficulty: 0.5, level_seed: 2148383652, terrain: {height_m: 0.3, approach_deg: 20.0, side: right}, tags: [step_approach]}
  - {id: step_h0.30_a25, env_id: CrawlerStep-v0, difficulty: 0.5, level_seed: 2148383653, terrain: {height_m: 0.3, approach_deg: 25.0, side: right}, tags: [step_approach]}
  - {id: step_h0.30_a30, env_id: CrawlerStep-v0, difficulty: 0.5, level_seed: 2148383654, terrain: {height_m: 0.3, approach_deg: 30.0, side: right}, tags: [step_approach]}
  - {id: step_h0.30_a35, env_id: CrawlerStep-v0, difficulty: 0.5, level_seed: 2148383655, terrain: {height_m: 0.3, approach_deg: 35.0, side: right}, tags: [step_approach]}
  - {id: step_h0.30_a40, env_id: CrawlerStep-v0, difficulty: 0.5, level_seed: 2148383656, terrain: {height_m: 0.3, approach_deg: 40.0, side: right}, tags: [step_approach]}
  - {id: step_h0.30_a45, env_id: CrawlerStep-v0, difficulty: 0.5, level_seed: 2148383657, terrain: {height_m: 0.3, approach_deg: 45.0, side: right}, tags: [step_approach]}
  - {id: step_h0.30_a50, env_id: CrawlerStep-v0, difficulty: 0.5, level_seed: 2148383658, terrain: {height_m: 0.3, approach_deg: 50.0, side: right}, tags: [step_approach]}
  - {id: step_h0.30_a55, env_id: CrawlerStep-v0, difficulty: 0.5, level_seed: 2148383659, terrain: {height_m: 0.3, approach_deg: 55.0, side: right}, tags: [step_approach]}
  - {id: step_h0.30_a60, env_id: CrawlerStep-v0, difficulty: 0.5, level_seed: 2148383660, terrain: {height_m: 0.3, approach_deg: 60.0, side: right}, tags: [step_approach]}
  - {id: corridor_w0.70_t1x90_s0, env_id: CrawlerCorridor-v0, difficulty: 0.5, level_seed: 2148384648, terrain: {width_m: 0.7, num_turns: 1, turn_deg: 90.0, step_height_m: 0.0}, tags: [corridor_wall]}
  - {id: corridor_w0.70_t1x90_s1, env_id: CrawlerCorridor-v0, difficulty: 0.5, level_seed: 2148384649, terrain: {width_m: 0.7, num_turns: 1, turn_deg: 90.0, step_height_m: 0.0}, tags: [corridor_wall]}
  - {id: corridor_w0.80_t1x90_s0, env_id: CrawlerCorridor-v0, difficulty: 0.5, level_seed: 2148384650, terrain: {width_m: 0.8, num_turns: 1, turn_deg: 90.0, step_height_m: 0.0}, tags: [corridor_wall]}
  - {id: corridor_w0.80_t1x90_s1, env_id: CrawlerCorridor-v0, difficulty: 0.5, level_seed: 2148384651, terrain: {width_m: 0.8, num_turns: 1, turn_deg: 90.0, step_height_m: 0.0}, tags: [corridor_wall]}
  - {id: corridor_w1.00_t1x90_s0, env_id: CrawlerCorridor-v0, difficulty: 0.5, level_seed: 2148384652, terrain: {width_m: 1.0, num_turns: 1, turn_deg: 90.0, step_height_m: 0.0}, tags: [corridor_wall]}
  - {id: corridor_w1.00_t1x90_s1, env_id: CrawlerCorridor-v0, difficulty: 0.5, level_seed: 2148384653, terrain: {width_m: 1.0, num_turns: 1, turn_deg: 90.0, step_height_m: 0.0}, tags: [corridor_wall]}
  - {id: corridor_w0.80_t2x60_s0, env_id: CrawlerCorridor-v0, difficulty: 0.5, level_seed: 2148384654, terrain: {width_m: 0.8, num_turns: 2, turn_deg: 60.0, step_height_m: 0.0}, tags: [corridor_wall]}
  - {id: corridor_w0.80_t2x60_s1, env_id: CrawlerCorridor-v0, difficulty: 0.5, level_seed: 2148384655, terrain: {width_m: 0.8, num_turns: 2, turn_deg: 60.0, step_height_m: 0.0}, tags: [corridor_wall]}
  - {id: corridor_w0.80_t3x45_s0, env_id: CrawlerCorridor-v0, difficulty: 0.5, level_seed: 2148384656, terrain: {width_m: 0.8, num_turns: 3, turn_deg: 45.0, step_height_m: 0.0}, tags: [corridor_wall]}
  - {id: corridor_w0.80_t3x45_s1, env_id: CrawlerCorridor-v0, difficulty: 0.5, level_seed: 2148384657, terrain: {width_m: 0.8, num_turns: 3, turn_deg: 45.0, step_height_m: 0.0}, tags: [corridor_wall]}
  - {id: slope_i10_a80, env_id: CrawlerSlope-v0, difficulty: 0.5, level_seed: 2148385648, terrain: {incline_deg: 10.0, approach_deg: 80.0}, tags: [slope_side]}
  - {id: slope_i15_a80, env_id: CrawlerSlope-v0, difficulty: 0.5, level_seed: 2148385649, terrain: {incline_deg: 15.0, approach_deg: 80.0}, tags: [slope_side]}
  - {id: slope_i20_a80, env_id: CrawlerSlope-v0, difficulty: 0.5, level_seed: 2148385650, terrain: {incline_deg: 20.0, approach_deg: 80.0}, tags: [slope_side]}
  - {id: slope_i25_a80, env_id: CrawlerSlope-v0, difficulty: 0.5, level_seed: 2148385651, terrain: {incline_deg: 25.0, approach_deg: 80.0}, tags: [slope_side]}
  - {id: slope_i30_a80, env_id: CrawlerSlope-v0, difficulty: 0.5, level_seed: 2148385652, terrain: {incline_deg: 30.0, approach_deg: 80.0}, tags: [slope_side]}
  - {id: slope_i35_a80, env_id: CrawlerSlope-v0, difficulty: 0.5, level_seed: 2148385653, terrain: {incline_deg: 35.0, approach_deg: 80.0}, tags: [slope_side]}
  - {id: irregular_h0.10_s0, env_id: CrawlerRandomSteps-v0, difficulty: 0.5, level_seed: 2148386648, terrain: {max_height_m: 0.1, approach_deg: 45.0}, tags: [irregular_side_steps]}
  - {id: irregular_h0.10_s1, env_id: CrawlerRandomSteps-v0, difficulty: 0.5, level_seed: 2148386649, terrain: {max_height_m: 0.1, approach_deg: 45.0}, tags: [irregular_side_steps]}
  - {id: irregular_h0.15_s0, env_id: CrawlerRandomSteps-v0, difficulty: 0.5, level_seed: 2148386650, terrain: {max_height_m: 0.15, approach_deg: 45.0}, tags: [irregular_side_steps]}
  - {id: irregular_h0.15_s1, env_id: CrawlerRandomSteps-v0, difficulty: 0.5, level_seed: 2148386651, terrain: {max_height_m: 0.15, approach_deg: 45.0}, tags: [irregular_side_steps]}
  - {id: irregular_h0.20_s0, env_id: CrawlerRandomSteps-v0, difficulty: 0.5, level_seed: 2148386652, terrain: {max_height_m: 0.2, approach_deg: 45.0}, tags: [irregular_side_steps]}
  - {id: irregular_h0.20_s1, env_id: CrawlerRandomSteps-v0, difficulty: 0.5, level_seed: 2148386653, terrain: {max_height_m: 0.2, approach_deg: 45.0}, tags: [irregular_side_steps]}
  - {id: irregular_h0.25_s0, env_id: CrawlerRandomSteps-v0, difficulty: 0.5, level_seed: 2148386654, terrain: {max_height_m: 0.25, approach_deg: 45.0}, tags: [irregular_side_steps]}
  - {id: irregular_h0.25_s1, env_id: CrawlerRandomSteps-v0, difficulty: 0.5, level_seed: 2148386655, terrain: {max_height_m: 0.25, approach_deg: 45.0}, tags: [irregular_side_steps]}
  - {id: irregular_h0.30_s0, env_id: CrawlerRandomSteps-v0, difficulty: 0.5, level_seed: 2148386656, terrain: {max_height_m: 0.3, approach_deg: 45.0}, tags: [irregular_side_steps]}
  - {id: irregular_h0.30_s1, env_id: CrawlerRandomSteps-v0, difficulty: 0.5, level_seed: 2148386657, terrain: {max_height_m: 0.3, approach_deg: 45.0}, tags: [irregular_side_steps]}
