"""The four papers' figures that the testbed's results are held against, typed in once, each cited.

Every number here is read from the paper's text, a table or a figure caption in
``shared/seeds`` (paper 000: OM-ELM; 001: Optimistic Exponential Weights; 002: online multimodal
ensembles and imitation; 003: proximal force sensing). ``value`` is the figure where the paper gives
one, ``None`` where its claim is qualitative (a curve's shape, who wins); ``text`` is the claim in the
paper's own terms. The scorecard (``testbed reproduce``) prints each beside the simulated figure.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Reference", "REFERENCES", "PAPERS", "IMITATION_SUCCESSES", "TABLE1_MSE", "OEW_P_TRUE",
           "RECOGNITION_TEST_ACCURACY", "FIG9"]

#: the papers, by number
PAPERS = {
    "000": "Online multi-kernel extreme learning machine (OM-ELM) for incremental fusion of robotic sensory features",
    "001": "Online learning for multimodal data fusion (Optimistic Exponential Weights)",
    "002": "Online multimodal ensemble learning using self-learned sensorimotor representations",
    "003": "Learning to exploit proximal force sensing: a comparison approach",
}


#: paper 002 sec. 5.2: successful repetitions of the imitation task, of those run
IMITATION_SUCCESSES = (45, 50)
#: paper 002 Table 1: MSE (mean, std) over 10 repetitions, no constraint
TABLE1_MSE = {
    "ann": {"vision_x": (0.0053, 0.0047), "vision_y": (0.0116, 0.0064), "touch": (0.55, 0.24)},
    "lwpr": {"vision_x": (0.0023, 0.0001), "vision_y": (0.0087, 0.0022), "touch": (0.48, 0.33)},
    "proposed": {"vision_x": (0.00037, 0.00004), "vision_y": (0.00050, 0.00017), "touch": (0.121, 0.054)},
}
#: paper 001: OEW's probability of the true object, by (object, uniform prior?) (Table I; Table II U-OEW, NU-OEW)
OEW_P_TRUE = {("book", True): 0.9834, ("water_bottle", True): 0.5481, ("water_bottle", False): 0.7844}
#: paper 000: test accuracy after 20 epochs where its text gives one (BDH-5: Fig. 7(d), OM-ELM 73.19 %;
#: BDH-KDC-10's Fig. 7(a) is a curve only: OM-ELM and OM-2 close, OM-2 slightly ahead from the third pass)
RECOGNITION_TEST_ACCURACY = {"bottles5": {"OM-ELM": 0.7319}, "objects10": {}}
#: paper 002 Fig. 9's statements per row
FIG9 = {"ens-all": "rank 1 on train and test", "lwpr": "best single family"}


@dataclass(frozen=True)
class Reference:
    """One of a paper's figures: the paper, where in it, the value (None when qualitative), the claim."""

    paper: str
    where: str
    value: float | None
    text: str

    def cite(self) -> str:
        figure = "" if self.value is None else f"{self.value:g}, "
        return f"{figure}paper {self.paper} {self.where}"


REFERENCES: dict[str, Reference] = {
    # paper 003 (section 1.4, Figs. 1.3-1.7; conclusions, section 1.5)
    "003.model_few_samples": Reference(
        "003", "sec. 1.5, Figs. 1.3-1.6", None,
        "the model-based method requires very few samples (in the order of ten) for acceptable predictions "
        "and is insensitive to the training-set size"),
    "003.learners_need_data": Reference(
        "003", "sec. 1.1 and Figs. 1.3-1.6", None,
        "machine learning methods benefit from larger data sets: with few samples the model is better"),
    "003.learners_beat_model": Reference(
        "003", "Figs. 1.3-1.6", 10.0,
        "with large training sets LS-SVM and the network reach an NMSE about an order of magnitude below the model's"),
    "003.velocity_helps": Reference(
        "003", "sec. 1.5", None,
        "machine learning methods improve their prediction when including velocity data, at the cost of larger "
        "training sets"),
    "003.acceleration_no_help": Reference(
        "003", "sec. 1.5", None, "acceleration does not significantly improve performance"),
    "003.euclidean_p_small": Reference(
        "003", "Fig. 1.7", None,
        "Euclidean subsampling on joint positions gives a significant improvement over random subsampling for "
        "small data sets"),
    "003.random_pva": Reference(
        "003", "Fig. 1.7", None,
        "random subsampling performs better than Euclidean subsampling based on positions, velocities and "
        "accelerations"),
    "003.contact_detection": Reference(
        "003", "eq. 1.3", None, "external forces are detected from x_E = x - x_I once the internal forces are known"),
    # paper 000 (section 4, Figs. 5 and 7, Table 2)
    "000.fusion": Reference(
        "000", "Figs. 5a and 7a, sec. 4.3", None,
        "on the multi-modal BDH-KDC-10 (tactile + depth) the fused learner beats a single modality"),
    "000.om_elm_accuracy": Reference(
        "000", "Fig. 7a, sec. 4.3", None,
        "OM-ELM obtains a test accuracy similar to OM-2's and above OMCL, OMKC and the OS-ELM ensemble"),
    "000.om_elm_cheapest": Reference(
        "000", "Table 2", 6362.6,
        "OM-ELM consumed the least training time (20 epochs) in every recognition problem "
        "(BDH-KDC-10: 6362.6 s against 7791.7-38013 s)"),
    "000.bdh5_accuracy": Reference(
        "000", "Fig. 7d, sec. 4.3", RECOGNITION_TEST_ACCURACY["bottles5"]["OM-ELM"],
        "the best OM-ELM gets a testing accuracy of 73.19 % on BDH-5"),
    # paper 001 (section IV, Tables I and II)
    "001.book": Reference(
        "001", "Table I", OEW_P_TRUE[("book", True)],
        "OEW assigns the book (the unknown) a probability of 0.9834 from a uniform prior"),
    "001.bottle_uniform": Reference(
        "001", "Table II (U-OEW)", OEW_P_TRUE[("water_bottle", True)],
        "with a uniform prior OEW gives the water bottle 0.5481 against 0.4371 for the similar flask"),
    "001.bottle_prior": Reference(
        "001", "Table II (NU-OEW)", OEW_P_TRUE[("water_bottle", False)],
        "a prior favouring the bottle (from another modality) raises its probability to 0.7844"),
    "001.oew_beats_ew": Reference(
        "001", "Fig. 5", None, "OEW surpasses the classical Exponential Weights algorithm"),
    # paper 002 (section 5, Figs. 9, 12, 13 and Table 1)
    "002.fig9_train": Reference(
        "002", "Fig. 9a", 1.0,
        "the heterogeneous ensemble has the lowest RMSE on the training data of all models and ensembles"),
    "002.fig9_test": Reference(
        "002", "Fig. 9b", 1.0,
        "the heterogeneous ensemble has the lowest RMSE on the test data (the trajectories executed while "
        "imitating)"),
    "002.imitation_successes": Reference(
        "002", "sec. 5.2", IMITATION_SUCCESSES[0] / IMITATION_SUCCESSES[1],
        "45 of 50 repetitions of the imitation task succeeded (90 %)"),
    "002.table1": Reference(
        "002", "Table 1", None,
        "the proposed method has a lower MSE than the ANN and LWPR inverse models in vision x, vision y and touch"),
    "002.fig12_primitives": Reference(
        "002", "Fig. 12b", None, "the imitation error falls as the number of babbling primitives grows"),
    "002.fig13_constraints": Reference(
        "002", "Fig. 13, sec. 5.2", None,
        "the task was completed under every constraint case: none, shoulder pitch, shoulder yaw, both"),
}
