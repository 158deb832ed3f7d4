"""The sample logs shipped in `sample_logs/`: which scenario, which style, what the truth is."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class SampleLog:
    stem: str
    scenario: str
    style: str
    truth: str


SAMPLES = (
    SampleLog("fault_free", "fault_free", "osc", "no failure"),
    SampleLog("bow1_total", "bow1_total", "osc", "bow1 dead from 1500 s (paper case 011111)"),
    SampleLog("bow2_total", "bow2_total", "osc", "bow2 dead from 1500 s (case 101111)"),
    SampleLog("stern1_total", "stern1_total", "osc", "stern1 dead from 1500 s (case 110111)"),
    SampleLog("stern2_total", "stern2_total", "osc", "stern2 dead from 1500 s (case 111011)"),
    SampleLog("main_port_total", "main_port_total", "osc", "main_port dead from 1500 s (case 111101)"),
    SampleLog("main_stbd_total", "main_stbd_total", "osc", "main_stbd dead from 1500 s (case 111110)"),
    SampleLog("bow_two_episodes", "bow_two_episodes", "osc",
              "bow1 dead 1500-1900 s then recovers; bow2 dead from 2300 s (paper Fig. 5)"),
    SampleLog("bow1_partial50", "bow1_partial50", "osc", "bow1 at 50 % from 1500 s"),
    SampleLog("vessel_style_main_port", "main_port_total", "vessel",
              "vessel-logger style; main_port dead from 1500 s"),
    SampleLog("bow2_early", "bow2_early", "osc",
              "bow2 dead from 400 s, inside the first 20 minutes; hull and controller off the vessel file"),
    SampleLog("bow1_degraded_from_start", "bow1_degraded_from_start", "osc",
              "bow1 at 50 % from the first sample; hull and controller off the vessel file"),
    SampleLog("fault_free_wind_shift", "fault_free_wind_shift", "osc",
              "no failure; strong gusts and a wind direction wandering by 35 deg; hull off the vessel file"),
    SampleLog("psv5_stern_total", "psv5_stern_total", "osc",
              "PSV-5 (its stern tunnel alone in its group, 51 m from the bow tunnel); stern dead from 2000 s"),
)
