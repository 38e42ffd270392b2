% Mine Explorer: the tour over the candidate regions (strategy `tour`), read after rules.lp and the
% operator rules. phi1 (rules.lp) decides which regions are safe to explore; this part decides the
% order in which to visit all of them, not only the next one.
%
% Facts, besides those of rules.lp (lengths and costs in integer centimetres):
%   query(tour)       this decision is a tour.
%   tcost(A, B, C)    the cost of flying from A to B (rob: the drone; tour_end: home, where the tour
%                     ends), for the pairs the mission kept (each node's nearest few and every way home).
%   tworth(R, W)      what R's open frontier is worth (cm of flight, as worth/2).
%   afford(M)         under a budget: the battery affords M cm of flight beyond its reserve; the tour
%                     then visits the regions worth the most that still let the drone come home.
%   nn(A, B)          a nearest-neighbour tour, where the solver starts its search.
%   tkept(A, K)       under a budget: the share of A's way home that CheckPower keeps back (cm), which
%                     the tour must afford on top when it goes home from A.

% ---- base: the candidates --------------------------------------------------------------------------
% Every region phi1 finds safe (unexplored, clear, not flammable, wide enough, not avoided, not
% unreachable) with a known way there and an open frontier, wherever it lies: the tour looks past the
% robot's neighbours.
tour_safe(X) :- query(tour), open(X), vis(X, clear), gas(X, notFlammable), fsize(X, W), fdim(rob, D),
                W > D, not avoided(X), not unreachable(X).
tcand(X) :- tour_safe(X), dist(X, _), worth(X, _).

#program tour.
#defined tcost/3.  #defined tworth/2.  #defined afford/1.  #defined nn/2.  #defined tkept/2.
budgeted :- afford(_).
{ visit(X) } :- tcand(X), budgeted.
visit(X) :- tcand(X), not budgeted.
vnode(rob). vnode(tour_end). vnode(X) :- visit(X).

% A path from the drone through every visited candidate to home: one successor each, one predecessor
% each, every node reached from the drone (no sub-tour).
1 { next(A, B) : tcost(A, B, _), vnode(B) } 1 :- vnode(A), A != tour_end.
:- vnode(B), B != rob, #count { A : next(A, B) } != 1.
reached(rob).
reached(B) :- reached(A), next(A, B).
:- vnode(X), not reached(X).

% Under a budget: the way round and home must fit what the battery affords (orienteering).
:- afford(M), #sum { C, A, B : next(A, B), tcost(A, B, C); K, A, kept : next(A, tour_end), tkept(A, K) } > M.
#maximize { W@2, X : visit(X), tworth(X, W) }.
#minimize { C@1, A, B : next(A, B), tcost(A, B, C) }.
#heuristic next(A, B) : nn(A, B). [10, true]

#show next/2.  #show visit/1.
