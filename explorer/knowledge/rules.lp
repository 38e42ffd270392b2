% Mine Explorer: the high-level reasoner's rules (paper section IV, formulas phi1-phi4).
%
% Facts the reasoner receives (lengths and costs in integer centimetres; the reasoner feeds them as
% tables, explorer/knowledge/facts.py, and Reasoner.program() spells them out as text):
%   region(R, Type, Exp, Vis, Gas, W)  one per region (compact: fewer facts to build and hand
%                    over); the paper's predicates are derived from it below:
%                    type(R, branch|void|entry), exp(R, explored|notExplored),
%                    vis(R, clear|fog|dust|smoke|dirt|unknown), gas(R, flammable|notFlammable|unknown),
%                    fsize(R, W) (fSize: entrance width of R).
%   fdim(rob, D)     fDim: robot diameter.
%   conn(X, Y)       once per connected pair (made symmetric below).
%   loc(rob, R)      where the robot is.  home(R)      the region it started in.
%   cost(X, Y, C)    once per conn pair: cost of moving between X and Y (fMinNeigh / fMinCost).
%   dist(R, C)       fMinDist: path cost from the robot to R.   unreachable(R): no known path.
%   battery_pct(N)   remaining battery, percent (for operator rules).
%   flown(R)         the drone has been inside R (routes, phi3 and phi4, may pass it, explored or not).
%   worth(R, W)      what R's open frontier is worth, in cm of flight (the mission's estimate of what
%                    the camera will see through it); phi2 ranks neighbours by fMinDist less it.
%   query(next)      NextBestRgn (phi2, else phi3)      query(home)  BestRgnHome (phi4).
%   query(tour)      the tour over every candidate (tour.lp; phi1 decides the candidates, phi2 is off).
%   prefer(R)        the operator asked to explore R next: a candidate R goes first (phi2 when it is
%                    next to the robot's region, else phi3's goal when a route reaches it).
%
% Extension points for operator rules (added after this file):
%   avoid(R, Why)        R is no candidate to explore: rejected(R, avoid(Why)).
%   avoid_route(R, Why)  routes (phi3, phi4) do not pass through R.
%   penalty(R, C)        add C cm to R's cost when candidates are compared (phi2).

#defined region/6.  #defined dist/2.   #defined unreachable/1.  #defined battery_pct/1.  #defined avoid/2.
#defined avoid_route/2.  #defined penalty/2.  #defined home/1.  #defined loc/2.  #defined conn/2.
#defined cost/3.  #defined query/1.  #defined fdim/2.  #defined worth/2.  #defined flown/1.
#defined prefer/1.

% ---- the semantic network's predicates --------------------------------------------------------
region(R) :- region(R, _, _, _, _, _).
type(R, T) :- region(R, T, _, _, _, _).
exp(R, E) :- region(R, _, E, _, _, _).
vis(R, V) :- region(R, _, _, V, _, _).
gas(R, G) :- region(R, _, _, _, G, _).
fsize(R, W) :- region(R, _, _, _, _, W).
conn(X, Y) :- conn(Y, X).
cost(X, Y, C) :- cost(Y, X, C).
% visit(X, Y) (X explored and adjacent to Y) is shown by the graph; routes below use trav/reach.

here(Y) :- loc(rob, Y).
known(Y) :- exp(Y, explored).
known(Y) :- here(Y).
open(X) :- region(X), exp(X, notExplored).

% ---- phi1: candidate regions ------------------------------------------------------------------
% succ(X, Y): X is connected to the known region Y, unexplored, clear, not flammable, wide enough.
succ(X, Y) :- conn(X, Y), known(Y), exp(X, notExplored), vis(X, clear), gas(X, notFlammable),
              fsize(X, W), fdim(rob, D), W > D, not avoided(X), not unreachable(X).
avoided(X) :- avoid(X, _).
candidate(X) :- succ(X, _).

% Why a region is not a candidate: one atom per failed condition of phi1.
conn_known(X) :- conn(X, Y), known(Y).
rejected(X, explored) :- region(X), exp(X, explored).
rejected(X, vision(V)) :- open(X), vis(X, V), V != clear.
rejected(X, gas(G)) :- open(X), gas(X, G), G != notFlammable.
rejected(X, too_narrow(W, D)) :- open(X), fsize(X, W), fdim(rob, D), W <= D.
rejected(X, not_connected) :- not query(tour), open(X), not conn_known(X).  % a tour looks past neighbours
rejected(X, unreachable) :- open(X), unreachable(X).
rejected(X, avoid(Why)) :- open(X), avoid(X, Why).

% ---- phi2: the candidate next to the robot's region with the least fMinDist ----------------------
% ... less what its open frontier is worth (worth/2): between two neighbours a few metres apart, the
% one that opens onto a chamber beats the one that opens onto a dead end (the paper's phi2 compares
% fMinDist alone; without worth facts this is exactly that).
has_dist(X) :- dist(X, _).
extra(X, P) :- candidate(X), P = #sum { C : penalty(X, C) }.
fmindist(X, C + P) :- candidate(X), dist(X, C), extra(X, P).
fmindist(X, C + P) :- candidate(X), not has_dist(X), here(Y), cost(Y, X, C), extra(X, P).
near(X, C) :- not query(tour), succ(X, Y), here(Y), fmindist(X, C).
has_worth(X) :- worth(X, _).
worth_of(X, W) :- near(X, _), worth(X, W).
worth_of(X, 0) :- near(X, _), not has_worth(X).
score(X, C - W) :- near(X, C), worth_of(X, W).
closer(X2, X) :- score(X, S), score(X2, S2), S2 < S.
closer(X2, X) :- score(X, S), score(X2, S), X2 < X.
best(X, Y) :- near(X, _), here(Y), not closer(_, X), not preferred_near.
% the operator's preference goes first: next to the robot, it is phi2's choice; farther, phi2 gives way
% to phi3, whose goal it is when a route reaches it
preferred(X) :- prefer(X), candidate(X).
preferred_near :- preferred(X), near(X, _).
preferred_far :- preferred(X), not near(X, _).
best(X, Y) :- near(X, _), here(Y), preferred(X).
phi2 :- best(_, _), not preferred_far.

% ---- routes through known regions (phi3 and phi4) ----------------------------------------------
% Routes are only worked out when they can matter (BestRgnHome, or NextBestRgn without phi2).
need_routes :- query(home).
need_routes :- query(next), not phi2.
trav(X) :- need_routes, exp(X, explored), not avoid_route(X, _).
% Routes may also pass regions the drone has flown through without exploring them (one left because a
% hazard was sensed at its far end): it came that way. The paper's phi3 goes through the "visited"
% regions; without this, a drone beyond such a region saw no way to the candidates behind it and went
% home with a third of its battery left.
trav(X) :- need_routes, flown(X), not avoid_route(X, _).
trav(Y) :- need_routes, here(Y).
trav(H) :- need_routes, home(H), not avoid_route(H, _).
reach(Y) :- here(Y), need_routes.
reach(Z) :- reach(X), conn(X, Z), trav(Z).

% phi3 targets: candidates next to a reachable known region (only when phi2 does not hold).
target(X) :- query(next), not phi2, succ(X, Z), reach(Z).

% ---- why the chosen region won ------------------------------------------------------------------
chosen(X, cost(C)) :- phi2, best(X, _), near(X, C).
beaten(X, cost(C)) :- phi2, near(X, C), not best(X, _).
chosen(X, worth(W)) :- phi2, best(X, _), worth_of(X, W), W > 0.
chosen(X, preferred(operator)) :- phi2, best(X, _), preferred(X).
beaten(X, worth(W)) :- phi2, near(X, _), not best(X, _), worth_of(X, W), W > 0.
deferred(X, not_neighbour(Y)) :- phi2, candidate(X), not near(X, _), here(Y).

% ---- phi3 and phi4: choosing among routes ---------------------------------------------------------
% After the base part is ground, the reasoner computes fMinNeigh / fMinCost for the goals above (the
% cheapest chain of trav regions from the robot's region, with cost/3) and adds them as
%   route_cost(G, C)      the cheapest route's cost to goal G (cm)
%   route_parent(R, P)    P comes just before R on the cheapest route from the robot's region to R:
%                         one shortest-path tree for all goals (the robot's region is its root).
#program routes.
#defined route_cost/2.  #defined route_parent/2.
phi3 :- target(X), route_cost(X, _).
% The goal: the target with the least route cost, ties to the smaller region id (linear, unlike
% comparing every pair of targets).
least_route_cost(M) :- phi3, M = #min { C : target(X), route_cost(X, C) }.
preferred_goal(X) :- phi3, preferred(X), target(X), route_cost(X, _).
goal(X) :- least_route_cost(M), X = #min { X2 : target(X2), route_cost(X2, M) }, not preferred_goal(_).
goal(X) :- preferred_goal(X).
chosen(X, preferred(operator)) :- goal(X), preferred(X).
goal(H) :- query(home), home(H), route_cost(H, _).
no_way_home :- query(home), home(H), not route_cost(H, _).
no_way_home :- query(home), not home(_).
% The goal's route: walk the tree back from the goal to the robot's region.
on(G) :- goal(G).
on(P) :- on(R), route_parent(R, P).
route_next(P, R) :- on(R), route_parent(R, P).

bestNeigh(Z, Y) :- phi3, on(Z), here(Y).
bestHome(Z, Y) :- query(home), on(Z), here(Y).
chosen(X, cost(C)) :- phi3, goal(X), route_cost(X, C).
beaten(X, cost(C)) :- phi3, target(X), not goal(X), route_cost(X, C).
beaten(X, no_known_route) :- query(next), not phi2, candidate(X), not route_cost(X, _).
chosen(H, cost(C)) :- query(home), goal(H), route_cost(H, C).

#show succ/2.  #show best/2.  #show bestNeigh/2.  #show bestHome/2.
#show rejected/2.  #show chosen/2.  #show beaten/2.  #show deferred/2.  
#show goal/1.  #show route_next/2.  #show no_way_home/0.  #show phi2/0.  #show phi3/0.
