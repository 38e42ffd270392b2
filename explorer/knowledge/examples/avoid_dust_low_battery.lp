% Operator rule: with less than 30 % battery left, keep away from dust.
%
% Dust blinds the ToF sensor and slows the robot down, which a nearly empty battery cannot afford.
% phi1 already rejects regions whose own vision is not clear; this rule goes further when the
% battery is low: it rejects candidates that open onto a region where dust was reported, and keeps
% routes (phi3, phi4) out of explored regions where dust was seen.
%
% Needs the mission's battery_pct(N) fact (RegionCosts.battery_pct). Load it with
%   Reasoner().add_rules(EXAMPLES_DIR / "avoid_dust_low_battery.lp")
% or  explorer reason GRAPH.json --rules explorer/knowledge/examples/avoid_dust_low_battery.lp

low_battery :- battery_pct(N), N < 30.

avoid(R, dust_low_battery) :- low_battery, region(R), conn(R, D), vis(D, dust).
avoid_route(R, dust_low_battery) :- low_battery, exp(R, explored), vis(R, dust).
