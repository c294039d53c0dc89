"""Dataset 4: GMST (IAU 1982) from pyerfa erfa.gmst82 with UT1 = UTC.

Date split passed to erfa: dj1 = Julian Date of the preceding 0h UTC (always ends in .5),
dj2 = seconds of day / 86400 (UTC). UT1 = UTC, so dj1 + dj2 is taken as JD(UT1).
Times are built with exact integer arithmetic in tenths of a second, so utc_iso is exact.
No instant falls on a leap-second day.
"""
import datetime as dt
import json
import math
import os
import warnings
import erfa
warnings.simplefilter("ignore", erfa.ErfaWarning)
import nadir_common as C

JD_UNIX0 = 2440587.5  # JD of 1970-01-01 00:00


def split(day: dt.date, sod_ds: int):
    """(iso string, dj1, dj2) for a calendar day and seconds-of-day in tenths of a second."""
    dj1 = JD_UNIX0 + (day - dt.date(1970, 1, 1)).days
    dj2 = (sod_ds / 10.0) / 86400.0
    hh, rem = divmod(sod_ds, 36000)
    mm, rem = divmod(rem, 600)
    ss, ds = divmod(rem, 10)
    iso = f"{day.isoformat()}T{hh:02d}:{mm:02d}:{ss:02d}.{ds:d}"
    return iso, dj1, dj2


rows = []
ep = C.EPOCH_UTC
ep_ds = (ep.hour * 3600 + ep.minute * 60 + ep.second) * 10
for k in range(201):
    tot = ep_ds + 9973 * k
    day = ep.date() + dt.timedelta(days=tot // 864000)
    rows.append(split(day, tot % 864000))

extra = [
    ("2000-01-01", "12:00:00.0"), ("2000-03-20", "07:35:00.0"), ("2001-06-21", "00:00:00.0"),
    ("2002-01-01", "00:00:00.0"), ("2003-09-23", "10:47:12.5"), ("2004-02-29", "23:59:59.9"),
    ("2006-07-04", "16:20:00.0"), ("2008-01-01", "06:00:00.0"), ("2009-11-11", "11:11:11.1"),
    ("2011-05-05", "05:05:05.0"), ("2013-12-31", "18:30:00.0"), ("2015-04-01", "03:14:15.9"),
    ("2017-01-01", "00:00:00.0"), ("2018-08-08", "08:08:08.0"), ("2020-02-29", "12:00:00.0"),
    ("2021-10-10", "21:45:30.2"), ("2023-03-21", "09:24:00.0"), ("2025-06-30", "14:00:00.0"),
    ("2027-12-25", "01:02:03.4"), ("2029-07-17", "19:19:19.9"), ("2030-12-31", "23:00:00.0"),
]
for d, hms in extra:
    h, m, s = hms.split(":")
    sod_ds = (int(h) * 3600 + int(m) * 60) * 10 + int(round(float(s) * 10))
    rows.append(split(dt.date.fromisoformat(d), sod_ds))

out = []
maxdiff = 0.0
max_d2f = 0.0
for iso, dj1, dj2 in rows:
    g = erfa.gmst82(dj1, dj2)
    # independent re-implementation of the IAU 1982 expression (Aoki et al. 1982) for a cross-check
    t = ((dj1 - 2451545.0) + dj2) / 36525.0
    gsec = 24110.54841 - 86400.0 / 2 + (8640184.812866 + (0.093104 - 6.2e-6 * t) * t) * t
    g2 = math.fmod(math.fmod(dj1, 1.0) + math.fmod(dj2, 1.0) + gsec / 86400.0, 1.0) * 2 * math.pi
    g2 = g2 % (2 * math.pi)
    d = abs((g - g2 + math.pi) % (2 * math.pi) - math.pi)
    maxdiff = max(maxdiff, d)
    # dtf2d agrees with the split used?
    y, mo, dd = map(int, iso[:10].split("-"))
    hh, mi = int(iso[11:13]), int(iso[14:16])
    ss = float(iso[17:])
    d1, d2 = erfa.dtf2d("UTC", y, mo, dd, hh, mi, ss)
    max_d2f = max(max_d2f, abs((d1 - dj1) + (d2 - dj2)))
    out.append([iso, dj1, dj2, g])
C.write_csv("gmst_erfa.csv", ["utc_iso", "jd_utc_whole", "jd_utc_frac", "gmst_rad"], out)
checks = {"rows": len(out), "max_abs_diff_rad_erfa_vs_own_iau1982": maxdiff,
          "max_abs_diff_day_split_vs_erfa_dtf2d": max_d2f,
          "gmst_at_epoch_rad": out[0][3], "gmst_at_epoch_deg": math.degrees(out[0][3])}
json.dump(checks, open(os.path.join(C.DATA, "..", "checks", "gmst_erfa.json"), "w"), indent=1)
print(json.dumps(checks, indent=1))
